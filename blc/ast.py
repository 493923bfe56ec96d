"""The syntax tree: what the source says, with a Span on every node and no meaning yet."""
from __future__ import annotations

from dataclasses import dataclass, field

from .source import Span


@dataclass
class Node:
    span: Span


# ---- types -------------------------------------------------------------------------------
@dataclass
class NamedType(Node):
    name: str


@dataclass
class ArrayType(Node):
    elem: "TypeExpr"
    size: "Expr"


TypeExpr = NamedType | ArrayType


# ---- expressions -------------------------------------------------------------------------
@dataclass
class IntLit(Node):
    value: int


@dataclass
class FloatLit(Node):
    value: float
    text: str


@dataclass
class BoolLit(Node):
    value: bool


@dataclass
class IndexKw(Node):
    pass


@dataclass
class Name(Node):
    name: str


@dataclass
class Unary(Node):
    op: str
    operand: "Expr"


@dataclass
class Binary(Node):
    op: str
    left: "Expr"
    right: "Expr"


@dataclass
class Select(Node):
    cond: "Expr"
    then: "Expr"
    other: "Expr"


@dataclass
class Cast(Node):
    operand: "Expr"
    type: TypeExpr


@dataclass
class Field(Node):
    base: "Expr"
    name: str
    name_span: Span


@dataclass
class Index(Node):
    base: "Expr"
    index: "Expr"


@dataclass
class Arg(Node):
    name: str | None
    value: "Expr"


@dataclass
class Call(Node):
    name: str
    name_span: Span
    args: list[Arg]


@dataclass
class ArrayLit(Node):
    elems: list["Expr"]


@dataclass
class ArrayRep(Node):
    elem: "Expr"
    count: "Expr"


Expr = (IntLit | FloatLit | BoolLit | IndexKw | Name | Unary | Binary | Select | Cast | Field
        | Index | Call | ArrayLit | ArrayRep)


# ---- statements --------------------------------------------------------------------------
@dataclass
class Let(Node):
    name: str
    type: TypeExpr
    value: Expr


@dataclass
class Assign(Node):
    op: str  # "=", "+=", ...
    target: Expr
    value: Expr


@dataclass
class ExprStmt(Node):
    expr: Expr


@dataclass
class If(Node):
    cond: Expr
    then: list
    other: list | None


@dataclass
class For(Node):
    var: str
    lo: Expr
    hi: Expr
    body: list


@dataclass
class Return(Node):
    value: Expr | None


@dataclass
class Send(Node):
    port: str
    port_span: Span
    value: Expr


@dataclass
class Duration(Node):
    value: Expr
    unit: str
    unit_span: Span


@dataclass
class StartTimer(Node):
    timer: str
    duration: Duration


@dataclass
class StopTimer(Node):
    timer: str


@dataclass
class Activate(Node):
    module: str
    on: bool


# ---- behaviors ---------------------------------------------------------------------------
@dataclass
class InPort(Node):
    name: str
    type: TypeExpr
    init: Expr | None
    resolve: tuple[str, Span] | None


@dataclass
class OutPort(Node):
    name: str
    type: TypeExpr


@dataclass
class VarDecl(Node):
    name: str
    type: TypeExpr
    init: Expr | None


@dataclass
class TimerDecl(Node):
    name: str


@dataclass
class Rule(Node):
    kind: str  # whenever | on | expire | every | always
    cond: Expr | None = None          # whenever
    port: str | None = None           # on: port name; expire: timer name
    bind: str | None = None           # on: name bound to the message
    period: Duration | None = None    # every
    body: list = field(default_factory=list)


@dataclass
class Transition(Node):
    kind: str  # when | on | after
    target: str
    target_span: Span
    cond: Expr | None = None
    port: str | None = None
    bind: str | None = None
    after: Duration | None = None
    body: list = field(default_factory=list)


@dataclass
class State(Node):
    name: str
    entry: list = field(default_factory=list)
    during: list = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)


@dataclass
class Machine(Node):
    states: list[State]


@dataclass
class Behavior(Node):
    name: str
    replicas: Expr | None
    members: list
    module: str | None = None


# ---- top level ---------------------------------------------------------------------------
@dataclass
class ProgramDecl(Node):
    name: str
    rate: Expr | None
    rate_unit: str | None


@dataclass
class Import(Node):
    path: str | None  # None when the string had a bad escape (BL0004)


@dataclass
class TypeAlias(Node):
    name: str
    type: TypeExpr


@dataclass
class EnumDecl(Node):
    name: str
    members: list[tuple[str, Span]]


@dataclass
class StructDecl(Node):
    name: str
    fields: list[tuple[str, TypeExpr, Span]]


@dataclass
class ConstDecl(Node):
    name: str
    type: TypeExpr
    value: Expr


@dataclass
class ParamDecl(Node):
    name: str
    type: TypeExpr
    value: Expr


@dataclass
class FnParam(Node):
    name: str
    type: TypeExpr


@dataclass
class FnDecl(Node):
    name: str
    params: list[FnParam]
    ret: TypeExpr | None
    body: list


@dataclass
class SensorDecl(Node):
    name: str
    type: TypeExpr


@dataclass
class ActuatorDecl(Node):
    name: str
    type: TypeExpr
    init: Expr | None
    safe: Expr | None
    resolve: tuple[str, Span] | None


@dataclass
class ModuleDecl(Node):
    name: str
    flags: list[tuple[str, Span]]
    vars: list[VarDecl]
    behaviors: list[Behavior]


@dataclass
class Endpoint(Node):
    name: str
    sub: Expr | None
    port: str | None
    port_span: Span | None
    elem: Expr | None = None   # `B.out[k]`: one element of an array output


@dataclass
class Wire(Node):
    src: Endpoint
    dsts: list[Endpoint]
    priority: Expr | None
    delayed: bool


@dataclass
class Suppress(Node):
    kind: str  # suppress | inhibit
    target: Endpoint
    control: Endpoint
    duration: Duration
    delayed: bool


@dataclass
class NetFor(Node):
    var: str
    lo: Expr
    hi: Expr
    items: list


@dataclass
class Unit(Node):
    """One parsed file."""
    path: str
    items: list
