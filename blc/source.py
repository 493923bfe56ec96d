"""Source files and spans: where every piece of the program came from."""
from __future__ import annotations

import bisect
from dataclasses import dataclass


class SourceFile:
    """One .bl file's text, with the line table that turns offsets into line:col."""

    def __init__(self, path: str, text: str, display: str | None = None):
        self.path = path
        self.display = display or path
        self.text = text
        self._starts = [0]
        for i, ch in enumerate(text):
            if ch == "\n":
                self._starts.append(i + 1)

    def line_col(self, offset: int) -> tuple[int, int]:
        """1-based line and column of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = bisect.bisect_right(self._starts, offset) - 1
        return line + 1, offset - self._starts[line] + 1

    def line_text(self, line: int) -> str:
        if line < 1 or line > len(self._starts):
            return ""
        start = self._starts[line - 1]
        end = self.text.find("\n", start)
        return self.text[start:] if end < 0 else self.text[start:end]


@dataclass(frozen=True)
class Span:
    """A half-open range of characters in one source file."""

    file: SourceFile
    start: int
    end: int

    @property
    def line(self) -> int:
        return self.file.line_col(self.start)[0]

    @property
    def col(self) -> int:
        return self.file.line_col(self.start)[1]

    def where(self) -> str:
        line, col = self.file.line_col(self.start)
        return f"{self.file.display}:{line}:{col}"

    def to(self, other: "Span") -> "Span":
        return Span(self.file, min(self.start, other.start), max(self.end, other.end))

    def __repr__(self) -> str:  # keeps dataclass reprs short in debugging
        return f"Span({self.where()})"

    def __hash__(self) -> int:
        return hash((id(self.file), self.start, self.end))

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Span) and other.file is self.file
                and other.start == self.start and other.end == self.end)
