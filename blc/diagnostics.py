"""The one place that shapes and renders errors, warnings and notes (rustc style)."""
from __future__ import annotations

from dataclasses import dataclass, field

from .source import Span


@dataclass
class Label:
    span: Span
    message: str = ""


@dataclass
class Diagnostic:
    code: str
    severity: str  # "error" | "warning"
    message: str
    span: Span | None
    label: str = ""
    notes: list = field(default_factory=list)  # list[Label | str]

    def render(self) -> str:
        out = [f"{self.severity}[{self.code}]: {self.message}"]
        if self.span is not None:
            out.extend(_snippet(self.span, self.label))
        for note in self.notes:
            if isinstance(note, Label):
                out.append(f"note: {note.message}: {note.span.where()}")
            else:
                out.append(f"note: {note}")
        return "\n".join(out)


def _snippet(span: Span, label: str) -> list[str]:
    line, col = span.file.line_col(span.start)
    text = span.file.line_text(line)
    end_line, end_col = span.file.line_col(max(span.start, span.end - 1))
    width = (end_col - col + 1) if end_line == line else max(1, len(text) - col + 1)
    width = max(1, min(width, max(1, len(text) - col + 1)))
    gutter = " " * len(str(line))
    # Tabs and control characters would shift the caret; show them as spaces.
    shown = "".join(c if c.isprintable() else " " for c in text.expandtabs(1))
    caret = " " * (col - 1) + "^" * width
    return [
        f"{gutter}--> {span.where()}",
        f"{gutter} |",
        f"{line} | {shown}",
        f"{gutter} | {caret}" + (f" {label}" if label else ""),
    ]


class CompileError(Exception):
    """Raised to stop the pipeline after a stage reported errors."""


class Reporter:
    """Collects a stage's diagnostics; a stage reports all it finds, then the driver stops."""

    def __init__(self, werror: bool = False):
        self.diags: list[Diagnostic] = []
        self._seen: set = set()
        self.werror = werror

    def error(self, code, message, span=None, label="", notes=None):
        self._add(Diagnostic(code, "error", message, span, label, list(notes or [])))

    def warning(self, code, message, span=None, label="", notes=None):
        sev = "error" if self.werror else "warning"
        self._add(Diagnostic(code, sev, message, span, label, list(notes or [])))

    def _add(self, d: Diagnostic):
        # a network loop repeats its body; say each distinct thing once
        key = (d.code, d.message, d.span)
        if key not in self._seen:
            self._seen.add(key)
            self.diags.append(d)

    @property
    def has_errors(self) -> bool:
        return any(d.severity == "error" for d in self.diags)

    def checkpoint(self):
        if self.has_errors:
            raise CompileError()

    def render(self) -> str:
        return "\n\n".join(d.render() for d in self.diags)
