"""The language's types, their sizes and layout, and their names in C."""
from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class IntT:
    bits: int
    signed: bool

    @property
    def name(self) -> str:
        return ("i" if self.signed else "u") + str(self.bits)

    @property
    def lo(self) -> int:
        return -(1 << (self.bits - 1)) if self.signed else 0

    @property
    def hi(self) -> int:
        return (1 << (self.bits - 1)) - 1 if self.signed else (1 << self.bits) - 1

    def wrap(self, v: int) -> int:
        v &= (1 << self.bits) - 1
        if self.signed and v >= 1 << (self.bits - 1):
            v -= 1 << self.bits
        return v

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class BoolT:
    name = "bool"

    def __str__(self) -> str:
        return "bool"


@dataclass(frozen=True)
class FloatT:
    bits: int

    @property
    def name(self) -> str:
        return f"f{self.bits}"

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class FixedT:
    """Signed fixed point qI_F: I integer bits (sign included), F fraction bits."""
    ibits: int
    fbits: int

    @property
    def name(self) -> str:
        return f"q{self.ibits}_{self.fbits}"

    @property
    def storage(self) -> IntT:
        return IntT(self.ibits + self.fbits, True)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class EnumT:
    name: str
    members: tuple[str, ...]

    @property
    def storage(self) -> IntT:
        return IntT(8, False) if len(self.members) <= 256 else IntT(16, False)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class StructT:
    name: str
    fields: tuple[tuple[str, "Type"], ...]

    def field(self, name: str):
        for n, t in self.fields:
            if n == name:
                return t
        return None

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class ArrayT:
    elem: "Type"
    n: int

    @property
    def name(self) -> str:
        return f"[{self.elem}; {self.n}]"

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class VoidT:
    name = "void"

    def __str__(self) -> str:
        return "()"


Type = IntT | BoolT | FloatT | FixedT | EnumT | StructT | ArrayT | VoidT

BOOL = BoolT()
VOID = VoidT()
I32 = IntT(32, True)
I64 = IntT(64, True)
U8 = IntT(8, False)
U32 = IntT(32, False)
F32 = FloatT(32)
F64 = FloatT(64)

BUILTIN_TYPES: dict[str, Type] = {"bool": BOOL, "f32": F32, "f64": F64}
for _b in (8, 16, 32, 64):
    BUILTIN_TYPES[f"i{_b}"] = IntT(_b, True)
    BUILTIN_TYPES[f"u{_b}"] = IntT(_b, False)

_FIXED_RE = re.compile(r"^q([0-9]+)_([0-9]+)$")


def fixed_type(name: str) -> FixedT | None | str:
    """The fixed-point type a name like q8_8 spells; None if it is not such a name; a reason
    string if it looks like one but is not allowed."""
    m = _FIXED_RE.match(name)
    if not m:
        return None
    ib, fb = int(m.group(1)), int(m.group(2))
    if ib + fb not in (8, 16, 32) or ib < 1:
        return "a fixed-point type has 8, 16 or 32 bits in all, at least one of them integer"
    return FixedT(ib, fb)


def is_int(t) -> bool:
    return isinstance(t, IntT)


def is_numeric(t) -> bool:
    return isinstance(t, (IntT, FloatT, FixedT))


def is_scalar(t) -> bool:
    return isinstance(t, (IntT, FloatT, FixedT, BoolT, EnumT))


def size_align(t: Type) -> tuple[int, int]:
    """Size and alignment under natural alignment (gcc/clang on x86-64 and ARM)."""
    if isinstance(t, IntT):
        return t.bits // 8, t.bits // 8
    if isinstance(t, BoolT):
        return 1, 1
    if isinstance(t, FloatT):
        return t.bits // 8, t.bits // 8
    if isinstance(t, (FixedT, EnumT)):
        return size_align(t.storage)
    if isinstance(t, ArrayT):
        s, a = size_align(t.elem)
        return s * t.n, a
    if isinstance(t, StructT):
        off, align = 0, 1
        for _n, ft in t.fields:
            s, a = size_align(ft)
            off = (off + a - 1) // a * a + s
            align = max(align, a)
        return (off + align - 1) // align * align, align
    return 0, 1


def struct_offsets(fields) -> tuple[list[int], int, int]:
    """Offsets of a field list laid out as a C struct; also its size and alignment."""
    offs, off, align = [], 0, 1
    for _n, ft in fields:
        s, a = size_align(ft)
        off = (off + a - 1) // a * a
        offs.append(off)
        off += s
        align = max(align, a)
    size = (off + align - 1) // align * align
    return offs, max(size, 1) if not fields else size, align


def mangle(t: Type) -> str:
    """A C-identifier-safe spelling of a type, for generated type names."""
    if isinstance(t, ArrayT):
        return f"arr_{mangle(t.elem)}_{t.n}"
    return t.name
