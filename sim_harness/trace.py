"""Message traces of a BL_TRACE build: per tick deliveries, states, sensors, actuators; VCD, CSV, replay."""
from __future__ import annotations

import csv
import ctypes
import io
import os

TRACE_DELIVER, TRACE_STATE, TRACE_NODE = 1, 2, 0x10000
TRACE_WINDOW, TRACE_SEND, TRACE_TIMER, TRACE_MODULE = 3, 4, 5, 6   # bl_runtime.h
_EVENT = None   # ctypes types, made on first use


def _event_types():
    global _EVENT
    if _EVENT is None:
        class Event(ctypes.Structure):
            _fields_ = [("tick", ctypes.c_uint32), ("kind", ctypes.c_uint16),
                        ("what", ctypes.c_uint16), ("who", ctypes.c_int32),
                        ("value", ctypes.c_int64)]
        _EVENT = (Event, ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.POINTER(Event)))
    return _EVENT


# --- the columns: every scalar of the sensor and actuator structs ----------------------------

def scalars(fields: list, prefix: str = ""):
    """(column name, manifest scalar type, path of keys/indices) for each scalar in fields."""
    out = []

    def walk(name, t, path):
        if t["kind"] == "array":
            for i in range(t["len"]):
                walk(f"{name}[{i}]", t["elem"], path + (i,))
        elif t["kind"] == "struct":
            for f in t["fields"]:
                walk(f"{name}.{f['name']}", f["type"], path + (f["name"],))
        else:
            out.append((name, t, path))
    for f in fields:
        walk(prefix + f["name"], f["type"], (f["name"],))
    return out


def _get(value, path):
    for k in path:
        value = value[k]
    return value


def _bits(t: dict) -> int:
    return 1 if t["kind"] == "bool" else 8 * t["size"]


def valued(sink: dict) -> bool:
    """Whether the trace carries the values delivered to a sink: scalars but floats (the hook's
    value is an int64; aggregates and floats report 0). A manifest without types: yes."""
    t = sink.get("type")
    return t is None or t["kind"] in ("int", "bool", "fixed", "enum")


def _raw(x, t: dict):
    """A scalar as the integer (or float) the C struct holds: fixed point as its count."""
    if t["kind"] == "bool":
        return int(bool(x))
    if t["kind"] == "float":
        return float(x)
    return int(x)


class TraceLog:
    """Collects one run's trace: the hook's events and, each tick, the sensors and actuators."""

    def __init__(self, manifest: dict):
        self.man = manifest
        tr = manifest["trace"]
        self.sinks = tr["sinks"]
        self.insts = {i["id"]: i for i in tr["instances"]}
        self.events: list = []            # (tick, kind, what, who, value)
        self.sensors: list = []           # per tick: struct bytes
        self.actuators: list = []
        self._cb = None

    def attach(self, lib, state_ptr: int) -> None:
        """Point the program's trace hook at this log (again after every P_init)."""
        Event, Fn = _event_types()
        events = self.events

        def on_event(_user, ev):
            e = ev.contents
            events.append((e.tick, e.kind, e.what, e.who, e.value))
        if self._cb is None:
            self._cb = Fn(on_event)   # one reference for the library's lifetime
        try:
            fn = getattr(lib, self.man["c"]["set_trace"])
        except AttributeError:
            raise RuntimeError(f"{self.man['program']}: the library was built without "
                               "-DBL_TRACE") from None
        fn.argtypes = [ctypes.c_void_p, Fn, ctypes.c_void_p]
        fn.restype = None
        fn(state_ptr, self._cb, None)

    def clear(self) -> None:
        self.events.clear()
        self.sensors.clear()
        self.actuators.clear()

    def tick(self, sensor_bytes: bytes, actuator_bytes: bytes) -> None:
        self.sensors.append(bytes(sensor_bytes))
        self.actuators.append(bytes(actuator_bytes))

    # -- decoding ---------------------------------------------------------------------------
    def winner(self, sink: dict, who: int) -> str:
        if who >= TRACE_NODE:
            node = next(n for n in sink["nodes"] if n["id"] == who - TRACE_NODE)
            return f"{node['kind']} by {node['by']}"
        if who < 0:
            return "self" if sink["kind"] == "out" else "?"
        return sink["from"][who]

    def rows(self):
        """One dict a tick: tick, every sensor and actuator scalar, each sink's winner
        (`d:SINK`, empty when nothing arrived) and the value it delivered (`v:SINK`, scalars
        only, raw as the C holds it, empty when nothing arrived), each machine's state (`state:INSTANCE`), each
        message sent on an output (`o:OUTPUT`, empty when none), each node's window (`w:NODE`,
        ticks it still covers counting this one, 0 when closed), each timer running at the end
        of the tick (`t:INSTANCE.TIMER`) and each module active in the tick (`m:MODULE`)."""
        from blc.binding import struct_of, to_py
        S = struct_of(self.man["sensors"]["fields"])
        A = struct_of(self.man["actuators"]["fields"])
        scols = scalars(self.man["sensors"]["fields"])
        acols = scalars(self.man["actuators"]["fields"])
        machines = [i for i in self.man["trace"]["instances"] if i["states"]]
        state = {i["id"]: "" for i in machines}
        timers = self.timer_columns()
        running = {key: 0 for key, _name in timers}
        tr = self.man["trace"]
        outputs = tr.get("outputs", [])
        modules = tr.get("modules", [])
        active = {k: int(a) for k, a in enumerate(tr.get("modules_active", [True] * len(modules)))}
        nodes = self.node_columns()
        ev = sorted(self.events, key=lambda e: e[0])   # the hook reports in tick order already
        k = 0
        for t, (sb, ab) in enumerate(zip(self.sensors, self.actuators)):
            s, a = S.from_buffer_copy(sb), A.from_buffer_copy(ab)
            sv = {f["name"]: to_py(getattr(s, f["name"]), f["type"])
                  for f in self.man["sensors"]["fields"]}
            av = {f["name"]: to_py(getattr(a, f["name"]), f["type"])
                  for f in self.man["actuators"]["fields"]}
            row = {"tick": t}
            for name, ty, path in scols:
                row["s:" + name] = _raw(_get(sv, path), ty)
            for name, ty, path in acols:
                row["a:" + name] = _raw(_get(av, path), ty)
            won, got, sent, window = {}, {}, {}, {}
            mod_now = dict(active)
            while k < len(ev) and ev[k][0] == t:
                _t, kind, what, who, value = ev[k]
                if kind == TRACE_DELIVER:
                    won[what] = self.winner(self.sinks[what], who)
                    got[what] = value
                elif kind == TRACE_STATE:
                    state[what] = self.insts[what]["states"][who]
                elif kind == TRACE_WINDOW:
                    window[what] = who + 1      # this tick is in the window, and `who` more
                elif kind == TRACE_SEND:
                    sent[what] = value
                elif kind == TRACE_TIMER:
                    running[(what, who // 4)] = 1 if who % 4 == 0 else 0
                elif kind == TRACE_MODULE:
                    active[what] = who          # from the next tick on
                k += 1
            for j, sink in enumerate(self.sinks):
                row["d:" + sink["sink"]] = won.get(j, "")
                if valued(sink):
                    row["v:" + sink["sink"]] = got.get(j, "")
            for i in machines:
                row["state:" + i["instance"]] = state[i["id"]]
            for j, name in enumerate(outputs):
                row["o:" + name] = sent.get(j, "")
            for nid, name in nodes:
                row["w:" + name] = window.get(nid, 0)
            for key, name in timers:
                row["t:" + name] = running[key]
            for j, name in enumerate(modules):
                row["m:" + name] = mod_now[j]
            yield row

    def timer_columns(self) -> list:
        """((instance id, timer number), "Instance.timer") for every timer."""
        out = []
        for i in self.man["trace"]["instances"]:
            for n, name in enumerate(i.get("timers", [])):
                out.append(((i["id"], n), f"{i['instance']}.{name}"))
        return out

    def node_columns(self) -> list:
        """(node id, "kind by controller -> sink") for every suppression/inhibition node."""
        out = []
        for s in self.sinks:
            for n in s["nodes"]:
                out.append((n["id"], f"{n['id']}:{n['kind']} {s['sink']} by {n['by']}"))
        return sorted(out)

    def columns(self) -> list[str]:
        cols = ["tick"]
        cols += ["s:" + n for n, _t, _p in scalars(self.man["sensors"]["fields"])]
        cols += ["a:" + n for n, _t, _p in scalars(self.man["actuators"]["fields"])]
        cols += ["d:" + s["sink"] for s in self.sinks]
        cols += ["v:" + s["sink"] for s in self.sinks if valued(s)]
        cols += ["state:" + i["instance"] for i in self.man["trace"]["instances"] if i["states"]]
        cols += ["o:" + n for n in self.man["trace"].get("outputs", [])]
        cols += ["w:" + n for _id, n in self.node_columns()]
        cols += ["t:" + n for _k, n in self.timer_columns()]
        cols += ["m:" + n for n in self.man["trace"].get("modules", [])]
        return cols

    # -- writers ----------------------------------------------------------------------------
    def write_csv(self, path: str) -> str:
        """The compact table: one row a tick; numbers as the C struct holds them."""
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.columns(), lineterminator="\n")
            w.writeheader()
            for row in self.rows():
                w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        return path

    def write_vcd(self, path: str) -> str:
        """Value change dump for GTKWave: sensors, actuators, each sink's winning wire, each
        machine's state; a $comment maps the codes to names."""
        hz = int(self.man["tick_hz"])
        period_us = 1_000_000 // hz
        scols = scalars(self.man["sensors"]["fields"])
        acols = scalars(self.man["actuators"]["fields"])
        machines = [i for i in self.man["trace"]["instances"] if i["states"]]
        ids = _ids()
        sig = []   # (column, vcd id, kind: int|real|code, bits)
        hdr = io.StringIO()
        hdr.write(f"$date blc trace $end\n$version sim_harness.trace $end\n"
                  f"$timescale 1 us $end\n")
        notes = ["d.* signals: 0 nothing arrived; k+1 the k-th wire of the sink (priority "
                 "order), or 1 an output's own message; 200+n node n's suppressor. state.*: the state's "
                 "number."]
        for s in self.sinks:
            names = [f"{k + 1}={x}" for k, x in enumerate(s["from"])]
            names += [f"{200 + n['id']}={n['kind']} by {n['by']}" for n in s["nodes"]]
            notes.append(f"{s['sink']}: " + ", ".join(names))
        for i in machines:
            notes.append(f"{i['instance']}: " + ", ".join(f"{k}={n}" for k, n in
                                                          enumerate(i["states"])))
        hdr.write("$comment\n  " + "\n  ".join(notes) + "\n$end\n")
        hdr.write(f"$scope module {_vname(self.man['program'])} $end\n")
        for scope, cols, pre in (("sensors", scols, "s:"), ("actuators", acols, "a:")):
            hdr.write(f"$scope module {scope} $end\n")
            for name, ty, _p in cols:
                vid = next(ids)
                if ty["kind"] == "float":
                    hdr.write(f"$var real 64 {vid} {_vname(name)} $end\n")
                    sig.append((pre + name, vid, "real", 64))
                else:
                    b = _bits(ty)
                    hdr.write(f"$var wire {b} {vid} {_vname(name)} $end\n")
                    sig.append((pre + name, vid, "int", b))
            hdr.write("$upscope $end\n")
        hdr.write("$scope module delivered $end\n")
        for s in self.sinks:
            vid = next(ids)
            hdr.write(f"$var wire 16 {vid} {_vname(s['sink'])} $end\n")
            sig.append(("d:" + s["sink"], vid, "code", 16))
        hdr.write("$upscope $end\n$scope module values $end\n")
        for s in self.sinks:
            if valued(s):
                vid = next(ids)
                hdr.write(f"$var wire 32 {vid} {_vname(s['sink'])} $end\n")
                sig.append(("v:" + s["sink"], vid, "sent", 32))
        hdr.write("$upscope $end\n$scope module states $end\n")
        for i in machines:
            vid = next(ids)
            hdr.write(f"$var wire 8 {vid} {_vname(i['instance'])} $end\n")
            sig.append(("state:" + i["instance"], vid, "state", 8))
        hdr.write("$upscope $end\n$scope module sent $end\n")
        for name in self.man["trace"].get("outputs", []):
            vid = next(ids)
            hdr.write(f"$var wire 32 {vid} {_vname(name)} $end\n")
            sig.append(("o:" + name, vid, "sent", 32))
        hdr.write("$upscope $end\n$scope module windows $end\n")
        for _nid, name in self.node_columns():
            vid = next(ids)
            hdr.write(f"$var wire 32 {vid} {_vname(name)} $end\n")
            sig.append(("w:" + name, vid, "int", 32))
        hdr.write("$upscope $end\n$scope module timers $end\n")
        for _k, name in self.timer_columns():
            vid = next(ids)
            hdr.write(f"$var wire 1 {vid} {_vname(name)} $end\n")
            sig.append(("t:" + name, vid, "int", 1))
        hdr.write("$upscope $end\n$scope module modules $end\n")
        for name in self.man["trace"].get("modules", []):
            vid = next(ids)
            hdr.write(f"$var wire 1 {vid} {_vname(name)} $end\n")
            sig.append(("m:" + name, vid, "int", 1))
        hdr.write("$upscope $end\n$upscope $end\n$enddefinitions $end\n")
        codes = {}
        for s in self.sinks:
            c = {x: k + 1 for k, x in enumerate(s["from"])}
            c.update({f"{n['kind']} by {n['by']}": 200 + n["id"] for n in s["nodes"]})
            c.update({"": 0, "self": 1, "?": 0})
            codes["d:" + s["sink"]] = c
        for i in machines:
            codes["state:" + i["instance"]] = {n: k for k, n in enumerate(i["states"])}
            codes["state:" + i["instance"]][""] = 0
        last: dict = {}
        with open(path, "w") as f:
            f.write(hdr.getvalue())
            for row in self.rows():
                out = []
                for col, vid, kind, bits in sig:
                    v = row[col]
                    if kind in ("code", "state"):
                        v = codes[col].get(v, 0)
                    if last.get(vid, None) == v:
                        continue
                    last[vid] = v
                    if kind == "sent" and v == "":
                        out.append(f"bx {vid}")     # nothing sent this tick
                    elif kind == "real":
                        out.append(f"r{v!r} {vid}")
                    elif bits == 1:
                        out.append(f"{int(v)}{vid}")
                    else:
                        out.append(f"b{int(v) & ((1 << bits) - 1):b} {vid}")
                if out or row["tick"] == 0:
                    f.write(f"#{row['tick'] * period_us}\n" + "".join(x + "\n" for x in out))
        self.write_state_names(path, machines)
        return path

    @staticmethod
    def write_state_names(vcd_path: str, machines) -> list[str]:
        """Beside trace.vcd, trace.states/INSTANCE.txt for each machine: a GTKWave translate
        filter file (`00 Idle`), so that its states.* signal shows the states' names."""
        folder = os.path.splitext(vcd_path)[0] + ".states"
        os.makedirs(folder, exist_ok=True)
        paths = []
        for i in machines:
            p = os.path.join(folder, i["instance"] + ".txt")
            with open(p, "w") as f:
                f.write("".join(f"{k:02X} {n}\n" for k, n in enumerate(i["states"])))
            paths.append(p)
        return paths

    def write(self, folder: str) -> list[str]:
        os.makedirs(folder, exist_ok=True)
        return [self.write_csv(os.path.join(folder, "trace.csv")),
                self.write_vcd(os.path.join(folder, "trace.vcd"))]


def _ids():
    """VCD short identifiers: ! .. ~, then two characters, ..."""
    k = 0
    while True:
        n, s = k, ""
        while True:
            s += chr(33 + n % 94)
            n //= 94
            if n == 0:
                break
        yield s
        k += 1


def _vname(name: str) -> str:
    return "".join(c if c.isalnum() or c == "_" else {"[": "_", "]": "", ".": "__"}.get(c, "_")
                   for c in name)


# --- the harness side: a traced controller in the tick loop -------------------------------------

class TracedController:
    """A sim_harness CController of a -DBL_TRACE build that logs every tick into `log`."""

    def __init__(self, inner):
        self.inner = inner
        self.log = TraceLog(inner.manifest)

    def __getattr__(self, name):      # tick_hz, name, sensor_names, ... as the inner one
        return getattr(self.inner, name)

    def reset(self) -> None:
        self.inner.reset()            # P_init clears the hook: set it again
        self.log.clear()
        self.log.attach(self.inner.lib, self.inner._p_state)

    def tick_vec(self, analog, switches):
        a, b = self.inner.tick_vec(analog, switches)
        self.log.tick(self.inner.sensors.tobytes(), self.inner.actuators.tobytes())
        return a, b

    def tick(self, readings):
        a, b = self.inner.tick(readings)
        self.log.tick(self.inner.sensors.tobytes(), self.inner.actuators.tobytes())
        return a, b

    def clone(self):
        return TracedController(self.inner.clone())


def traced(program: str, workdir: str | None = None) -> TracedController:
    """A .bl program built with -DBL_TRACE (through blc.binding) as a harness controller."""
    from blc.binding import BuildError, compile_to_library

    from .controller import BUILD, CController, ControllerError
    if not program.endswith(".bl"):
        raise ControllerError(f"--trace needs a .bl program (blc builds it with -DBL_TRACE), "
                              f"not {program}")
    if not os.path.isfile(program):
        raise ControllerError(f"program not found: {program}")
    workdir = workdir or os.path.join(BUILD, "trace")
    try:
        lib, man, _c = compile_to_library(program, workdir, cc=os.environ.get("CC", "gcc"),
                                          cflags=["-DBL_TRACE"], werror=False)
    except BuildError as e:
        raise ControllerError(f"blc {program} with -DBL_TRACE failed:\n{e}") from None
    ctl = TracedController(CController(lib, man, name=program))
    ctl.reset()
    return ctl


# --- replay: the recorded sensors through the generated C alone ---------------------------------

def read_csv(path: str) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _parse(text: str, t: dict):
    if t["kind"] == "float":
        return float(text)
    return int(text)


def _value(t: dict, name: str, row: dict, pre: str):
    """A CSV row's scalar columns back into the nested value blc.binding takes."""
    if t["kind"] == "array":
        return [_value(t["elem"], f"{name}[{i}]", row, pre) for i in range(t["len"])]
    if t["kind"] == "struct":
        return {f["name"]: _value(f["type"], f"{name}.{f['name']}", row, pre) for f in t["fields"]}
    v = _parse(row[pre + name], t)
    return bool(v) if t["kind"] == "bool" else v


def replay_bytes(controller, sensor_bytes: list) -> list[bytes]:
    """The recorded sensor structs, byte for byte, through a fresh blc.binding.Controller;
    the actuator struct after each tick."""
    controller.init()
    out = []
    size = ctypes.sizeof(controller.sensors)
    for sb in sensor_bytes:
        ctypes.memmove(ctypes.addressof(controller.sensors), sb, size)
        controller.tick()
        out.append(bytes(controller.actuators))
    return out


def replay(controller, rows: list[dict]) -> list[dict]:
    """Tick a fresh blc.binding.Controller with each row's sensors; each tick's actuators as
    rows of `a:` columns, raw as in the CSV."""
    controller.init()
    man = controller.man
    acols = scalars(man["actuators"]["fields"])
    out = []
    for row in rows:
        sens = {f["name"]: _value(f["type"], f["name"], row, "s:")
                for f in man["sensors"]["fields"]}
        acts = controller.tick(**sens)
        out.append({"a:" + n: _raw(_get(acts, p), ty) for n, ty, p in acols})
    return out


def replay_mismatches(controller, rows: list[dict]) -> list[tuple]:
    """(tick, column, recorded, replayed) wherever the replay differs from the recording."""
    bad = []
    for row, got in zip(rows, replay(controller, rows)):
        for col, v in got.items():
            rec = _parse(row[col], {"kind": "float" if isinstance(v, float) else "int"})
            if rec != v and not (v != v and rec != rec):
                bad.append((int(row["tick"]), col, rec, v))
    return bad


def replay_main(argv) -> int:
    """`python -m sim_harness replay --program P.bl --trace out/sim/trace.csv`"""
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog="python -m sim_harness replay",
                                 description="Replay a recorded run's sensors through the "
                                             "generated C alone; compare the actuators.")
    ap.add_argument("--program", required=True, help="the .bl program the run used")
    ap.add_argument("--trace", required=True, help="its trace.csv")
    args = ap.parse_args(argv)
    from blc.binding import BuildError, load
    try:
        rows = read_csv(args.trace)
        ctl = load(args.program, os.path.join(_build_dir(), "replay"))
        bad = replay_mismatches(ctl, rows)
    except KeyError as e:
        print(f"error: {args.trace} has no column {e}: was it recorded from {args.program}?",
              file=sys.stderr)
        return 2
    except (OSError, BuildError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if bad:
        t, col, rec, got = bad[0]
        print(f"replay differs in {len(bad)} value(s); first at tick {t}: {col} recorded "
              f"{rec}, replayed {got}")
        return 1
    print(f"replayed {len(rows)} ticks: every actuator identical")
    return 0


def _build_dir() -> str:
    from .controller import BUILD
    return BUILD
