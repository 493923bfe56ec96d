"""The serial link's frames (docs/serial-protocol.md) in Python: COBS, CRC-16, layouts from a manifest."""
from __future__ import annotations

import json
from dataclasses import dataclass, field

VERSION = 1
HELLO, SENSORS, ACTUATORS, COMMAND, STATUS = 0x01, 0x02, 0x03, 0x04, 0x05
HEADER, CRC = 3, 2
HELLO_SIZE = 40
STATUS_SIZE = 48     # a STATUS reply: the 12 COUNTERS, u32 each
ACT_PREFIX = 3
FLAG_SAFE = 0x01
ROLE_CONTROLLER, ROLE_ROBOT, ROLE_ONBOARD = 0, 1, 2
F_BOOL = 0x01
CMD_CLEAR = 0x01
CMD_ENTRY = 3        # index u16, size u8, then the value
COUNTERS = ("frames", "cobs", "crc", "length", "overrun", "type", "dup", "order", "gap", "value", "hello", "field")


def status_payload(count: dict) -> bytes:
    """A STATUS reply: a receiver's counters, u32 little-endian each, in COUNTERS' order (saturated)."""
    return b"".join(min(count.get(k, 0), 0xFFFFFFFF).to_bytes(4, "little") for k in COUNTERS)


def status_counts(payload: bytes) -> dict | None:
    """The counters of a STATUS reply (a later version may append more), or None when it is too short."""
    if len(payload) < STATUS_SIZE:
        return None
    return {k: int.from_bytes(payload[4 * i:4 * i + 4], "little") for i, k in enumerate(COUNTERS)}


class ProtocolError(Exception):
    """A manifest the protocol cannot carry, or a frame that cannot be built."""


# --- bytes ---------------------------------------------------------------------------------------

def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no xor out)."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs_encode(data: bytes) -> bytes:
    out = bytearray([0])
    code_at, code = 0, 1
    for b in data:
        if b == 0:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
        else:
            out.append(b)
            code += 1
            if code == 0xFF:
                out[code_at] = code
                code_at, code = len(out), 1
                out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes | None:
    out, i, n = bytearray(), 0, len(data)
    while i < n:
        code = data[i]
        i += 1
        if code == 0 or code - 1 > n - i:
            return None
        block = data[i:i + code - 1]
        if 0 in block:
            return None
        out += block
        i += code - 1
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def encode_frame(ftype: int, seq: int, payload: bytes) -> bytes:
    body = bytes([ftype, seq & 0xFF, (seq >> 8) & 0xFF]) + bytes(payload)
    c = crc16(body)
    return cobs_encode(body + bytes([c & 0xFF, c >> 8])) + b"\0"


class Rx:
    """Bytes in, good frames out: (type, seq, payload); errors counted as the C receiver does."""

    def __init__(self, cap: int):
        self.cap = cap
        self.buf = bytearray()
        self.overflow = False
        self.count = dict.fromkeys(COUNTERS, 0)

    def feed(self, data: bytes) -> list:
        frames = []
        for b in data:
            if b:
                if len(self.buf) < self.cap:
                    self.buf.append(b)
                else:
                    self.overflow = True
                continue
            if self.overflow:
                self.overflow, self.buf = False, bytearray()
                self.count["overrun"] += 1
                continue
            if not self.buf:
                continue
            raw, self.buf = bytes(self.buf), bytearray()
            dec = cobs_decode(raw)
            if dec is None or len(dec) > self.cap:
                self.count["cobs"] += 1
                continue
            if len(dec) < HEADER + CRC:
                self.count["length"] += 1
                continue
            if crc16(dec[:-2]) != dec[-2] | (dec[-1] << 8):
                self.count["crc"] += 1
                continue
            self.count["frames"] += 1
            frames.append((dec[0], dec[1] | (dec[2] << 8), dec[HEADER:-CRC]))
        return frames


class Seq:
    """The receiving end's last used sequence number: newer frames pass, others are counted."""

    def __init__(self, count: dict):
        self.last, self.count = None, count

    def accept(self, seq: int) -> bool:
        if self.last is None:
            self.last = seq
            return True
        d = (seq - self.last) & 0xFFFF
        if d == 0:
            self.count["dup"] += 1
            return False
        if d >= 0x8000:
            self.count["order"] += 1
            return False
        self.count["gap"] += d - 1
        self.last = seq
        return True


# --- layouts ---------------------------------------------------------------------------------------

@dataclass
class Run:
    """`count` scalars of `size` bytes, contiguous in C from the member designator `path`."""
    path: str
    size: int
    count: int
    flags: int = 0


def _scalar(t: dict) -> bool:
    return t["kind"] in ("int", "bool", "float", "fixed", "enum")


def runs_of(fields: list) -> list:
    """A struct's fields flattened into runs of scalars, in declaration order."""
    out = []

    def walk(path: str, t: dict) -> None:
        k = t["kind"]
        if _scalar(t):
            out.append(Run(path, t["size"], 1, F_BOOL if k == "bool" else 0))
        elif k == "array":
            e = t["elem"]
            if _scalar(e):
                for start in range(0, t["len"], 255):
                    out.append(Run(f"{path}.v[{start}]", e["size"], min(255, t["len"] - start),
                                   F_BOOL if e["kind"] == "bool" else 0))
            else:
                for i in range(t["len"]):
                    walk(f"{path}.v[{i}]", e)
        elif k == "struct":
            for f in t["fields"]:
                walk(f"{path}.{f['name']}", f["type"])
        else:
            raise ProtocolError(f"type kind `{k}` cannot go on the serial link")

    for f in fields:
        walk(f["name"], f["type"])
    return out


@dataclass
class Scalar:
    """One scalar of a layout, in wire order: its name as the program writes it, its type."""
    name: str
    type: dict

    @property
    def size(self) -> int:
        return self.type["size"]


def scalars_of(fields: list) -> list:
    """Every scalar of a struct's fields, in wire order (the COMMAND frame's indices)."""
    out = []

    def walk(name: str, t: dict) -> None:
        if _scalar(t):
            out.append(Scalar(name, t))
        elif t["kind"] == "array":
            for i in range(t["len"]):
                walk(f"{name}[{i}]", t["elem"])
        elif t["kind"] == "struct":
            for f in t["fields"]:
                walk(f"{name}.{f['name']}", f["type"])
        else:
            raise ProtocolError(f"type kind `{t['kind']}` cannot go on the serial link")

    for f in fields:
        walk(f["name"], f["type"])
    return out


def scalar_bytes(t: dict, value) -> bytes:
    """A program-level value (a real for fixed point, an enum's name or number) as wire bytes."""
    import numpy as np
    k = t["kind"]
    if k == "bool":
        if value not in (0, 1, True, False):
            raise ProtocolError(f"a bool is 0 or 1, not {value!r}")
        return bytes([int(value)])
    if k == "enum" and isinstance(value, str):
        if value not in t["values"]:
            raise ProtocolError(f"enum {t.get('name')} has no value {value!r}")
        value = t["values"][value]
    if k == "fixed":
        value = round(float(value) * 2 ** t["frac_bits"])
    dt = wire_dtype(t)
    if dt.kind in "iu":
        info = np.iinfo(dt)
        if not info.min <= int(value) <= info.max:
            raise ProtocolError(f"{value!r} does not fit {t.get('name', k)}")
    return np.array([value], dtype=dt).tobytes()


def wire_dtype(t_or_fields):
    """The numpy dtype of a type's (or a field list's) wire bytes: packed, little-endian."""
    import numpy as np

    def dt(t):
        k = t["kind"]
        if k == "int":
            return np.dtype(f"<{'i' if t['signed'] else 'u'}{t['size']}")
        if k == "bool":
            return np.dtype("u1")
        if k == "float":
            return np.dtype(f"<f{t['size']}")
        if k in ("fixed", "enum"):
            s = t["storage"]
            return np.dtype(f"<{'i' if s[0] == 'i' else 'u'}{int(s[1:]) // 8}")
        if k == "array":
            return np.dtype((dt(t["elem"]), (t["len"],)))
        if k == "struct":
            return fields_dt(t["fields"])
        raise ProtocolError(f"type kind `{k}` cannot go on the serial link")

    def fields_dt(fields):
        return np.dtype([(f["name"], dt(f["type"])) for f in fields])

    return fields_dt(t_or_fields) if isinstance(t_or_fields, list) else dt(t_or_fields)


@dataclass
class Layout:
    """One direction's payload: the manifest section, its runs and its wire size."""
    section: dict
    runs: list = field(default_factory=list)
    wire_size: int = 0

    @classmethod
    def of(cls, section: dict) -> "Layout":
        runs = runs_of(section["fields"])
        return cls(section, runs, sum(r.size * r.count for r in runs))

    @property
    def scalars(self) -> list:
        return scalars_of(self.section["fields"])

    def dtype(self):
        return wire_dtype(self.section["fields"])

    def zeros(self):
        import numpy as np
        return np.zeros(1, dtype=self.dtype())[0]

    def pack(self, values) -> bytes:
        """A numpy record of self.dtype() (or a dict of field values) to wire bytes."""
        import numpy as np
        rec = np.zeros(1, dtype=self.dtype())
        if isinstance(values, dict):
            for k, v in values.items():
                rec[0][k] = v
        else:
            rec[0] = values
        b = rec.tobytes()
        assert len(b) == self.wire_size
        return b

    def unpack(self, data: bytes):
        """Wire bytes to a numpy record; None when a bool is neither 0 nor 1."""
        import numpy as np
        if len(data) != self.wire_size:
            raise ProtocolError(f"{len(data)} bytes for a {self.wire_size}-byte payload")
        o = 0
        for r in self.runs:
            if r.flags & F_BOOL and any(b > 1 for b in data[o:o + r.count]):
                return None
            o += r.size * r.count
        return np.frombuffer(bytes(data), dtype=self.dtype(), count=1)[0]


@dataclass
class Program:
    """What both ends of the link agree on, from one program's manifest."""
    manifest: dict
    sensors: Layout
    actuators: Layout
    hash: bytes
    tick_hz: int

    @classmethod
    def of(cls, manifest: dict) -> "Program":
        if manifest.get("manifest_version") != 1:
            raise ProtocolError(f"manifest_version {manifest.get('manifest_version')} is not 1")
        h = bytes.fromhex(manifest["layout_hash"])
        if len(h) != 32:
            raise ProtocolError("layout_hash is not 32 bytes of hex")
        if not 0 < int(manifest["tick_hz"]) < 65536:
            raise ProtocolError(f"tick_hz {manifest['tick_hz']} does not fit the hello's 16 bits")
        return cls(manifest, Layout.of(manifest["sensors"]), Layout.of(manifest["actuators"]), h,
                   int(manifest["tick_hz"]))

    @classmethod
    def load(cls, path: str) -> "Program":
        with open(path) as f:
            return cls.of(json.load(f))

    @property
    def max_frame(self) -> int:
        """The longest decoded frame either way, header and CRC included."""
        return HEADER + CRC + max(HELLO_SIZE, STATUS_SIZE, self.sensors.wire_size,
                                  ACT_PREFIX + self.actuators.wire_size)

    def hello(self, role: int) -> bytes:
        p = bytes([VERSION, role]) + self.tick_hz.to_bytes(2, "little")
        p += self.sensors.wire_size.to_bytes(2, "little") + self.actuators.wire_size.to_bytes(2, "little")
        return p + self.hash

    def hello_matches(self, payload: bytes) -> bool:
        return len(payload) == HELLO_SIZE and payload[0] == VERSION and payload[2:8] == self.hello(0)[2:8] \
            and payload[8:] == self.hash

    def act_payload(self, ack: int, flags: int, values) -> bytes:
        return (ack & 0xFFFF).to_bytes(2, "little") + bytes([flags]) + self.actuators.pack(values)

    def act_unpack(self, payload: bytes):
        """(ack, flags, record) of an actuator frame's payload, or None when its length is wrong."""
        if len(payload) != ACT_PREFIX + self.actuators.wire_size:
            return None
        rec = self.actuators.unpack(payload[ACT_PREFIX:])
        if rec is None:
            return None
        return payload[0] | (payload[1] << 8), payload[2], rec


# --- COMMAND: overrides of sensor scalars ----------------------------------------------------------

def command_payload(prog: Program, values: dict, clear: bool = True) -> bytes:
    """A COMMAND payload: {scalar name: program-level value, or None to drop that override}."""
    index = {sc.name: (i, sc) for i, sc in enumerate(prog.sensors.scalars)}
    out = bytearray([CMD_CLEAR if clear else 0])
    for name, v in values.items():
        if name not in index:
            raise ProtocolError(f"the program has no sensor scalar `{name}` (have {', '.join(index)})")
        i, sc = index[name]
        b = b"" if v is None else scalar_bytes(sc.type, v)
        out += i.to_bytes(2, "little") + bytes([len(b)]) + b
    return bytes(out)


class Overrides:
    """The receiving end's overrides, as the C firmware keeps them: per scalar index, wire bytes."""

    def __init__(self, prog: Program):
        self.prog = prog
        self.scalars = prog.sensors.scalars
        self.values = {}

    def check(self, payload: bytes):
        """None when the payload is good, else the counter it goes to (length, field, value)."""
        if len(payload) < 1:
            return "length"
        at = 1
        while at < len(payload):
            if len(payload) - at < CMD_ENTRY:
                return "length"
            i, n = payload[at] | (payload[at + 1] << 8), payload[at + 2]
            if i >= len(self.scalars) or (n and n != self.scalars[i].size):
                return "field"
            at += CMD_ENTRY
            if len(payload) - at < n:
                return "length"
            if n and self.scalars[i].type["kind"] == "bool" and payload[at] > 1:
                return "value"
            at += n
        return None

    def apply(self, payload: bytes) -> None:
        if payload[0] & CMD_CLEAR:
            self.values = {}
        at = 1
        while at + CMD_ENTRY <= len(payload):
            i, n = payload[at] | (payload[at + 1] << 8), payload[at + 2]
            at += CMD_ENTRY
            if n:
                self.values[i] = bytes(payload[at:at + n])
            else:
                self.values.pop(i, None)
            at += n

    def wire(self, sensors: bytes) -> bytes:
        """A sensors payload with the overrides put in."""
        out, at = bytearray(sensors), 0
        for i, sc in enumerate(self.scalars):
            if i in self.values:
                out[at:at + sc.size] = self.values[i]
            at += sc.size
        return bytes(out)

    def mask(self) -> bytes:
        m = bytearray(max(1, (len(self.scalars) + 7) // 8))
        for i in self.values:
            m[i // 8] |= 1 << (i % 8)
        return bytes(m)
