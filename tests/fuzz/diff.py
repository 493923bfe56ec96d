"""Differential checking: the reference interpreter (blc/interp.py) against the compiled C."""
from __future__ import annotations

import math
import os
import random
import shutil
import tempfile

from blc.binding import Controller, compile_to_library
from blc.driver import compile_ir
from blc.interp import Interpreter, f32
from blc.types import ArrayT, BoolT, EnumT, FixedT, FloatT, IntT, StructT

# (compiler, flags): each builds the generated C into a shared library
COMPILERS = [("gcc", ["-O0"]), ("gcc", ["-O2"]), ("clang", ["-O1"]), ("tcc", [])]


def available(compilers=COMPILERS):
    return [(cc, fl) for cc, fl in compilers if shutil.which(cc)]


def random_value(t, rnd: random.Random, floats_special=False):
    """A sensor or parameter value: extremes and small numbers more often than not."""
    if isinstance(t, BoolT):
        return rnd.random() < 0.5
    if isinstance(t, (IntT, FixedT, EnumT)):
        st = t if isinstance(t, IntT) else t.storage
        if isinstance(t, EnumT):
            return rnd.randrange(len(t.members))
        r = rnd.random()
        if r < 0.15:
            return rnd.choice([st.lo, st.hi, 0, 1, st.hi - 1, st.lo + 1 if st.lo else 2])
        if r < 0.6:
            return max(st.lo, min(st.hi, rnd.randint(-40, 40)))
        return rnd.randint(st.lo, st.hi)
    if isinstance(t, FloatT):
        if floats_special and rnd.random() < 0.1:
            return rnd.choice([math.inf, -math.inf, math.nan, 0.0, -0.0])
        v = rnd.choice([rnd.uniform(-100, 100), float(rnd.randint(-50, 50)), 0.5, -2.0])
        return f32(v) if t.bits == 32 else v
    if isinstance(t, ArrayT):
        return [random_value(t.elem, rnd, floats_special) for _ in range(t.n)]
    if isinstance(t, StructT):
        return {n: random_value(ft, rnd, floats_special) for n, ft in t.fields}
    raise TypeError(t)


def same(a, b) -> bool:
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) or isinstance(b, float):
        # bit for bit, but for a NaN's sign and payload (docs/language.md, section 5.5)
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    return a == b


class Mismatch(AssertionError):
    pass


def build(path: str, workdir: str, compilers=None):
    """The checked IR and one Controller per compiler for the program at path."""
    prog, rep = compile_ir(path)
    if prog is None:
        raise ValueError(rep.render())
    ctrls = []
    for cc, flags in available(compilers or COMPILERS):
        d = os.path.join(workdir, f"{cc}{''.join(flags)}")
        lib, man, _c = compile_to_library(path, d, cc=cc, cflags=flags)
        ctrls.append((f"{cc} {' '.join(flags)}".strip(), Controller(lib, man)))
    return prog, ctrls


def run_diff(prog, ctrls, ticks: int, rnd: random.Random, param_changes=True):
    """Ticks the interpreter and every build with the same random sensors (float sensors
    NaN, infinities and -0.0 now and then) and, now and then, parameters; raises Mismatch at the
    first actuator that differs. Returns the ticks run."""
    it = Interpreter(prog)
    for _name, c in ctrls:
        c.init()
    sensors = {n: random_value(t, rnd, True) for n, t, _s in prog.sensors}
    hold = 0
    for k in range(ticks):
        if hold <= 0:  # sensors hold for a few ticks, then change
            for n, t, _s in prog.sensors:
                if rnd.random() < 0.7:
                    sensors[n] = random_value(t, rnd, True)
            hold = rnd.choice([1, 1, 2, 3, 5, 8])
        hold -= 1
        if param_changes and prog.params and rnd.random() < 0.05:
            n, t, _v, _s = rnd.choice(prog.params)
            v = random_value(t, rnd)
            it.params[n] = v
            for _name, c in ctrls:
                c.set_param(n, v)
        want = it.tick(sensors)
        for name, c in ctrls:
            got = c.tick(**sensors)
            for a in want:
                if not same(want[a], got[a]):
                    raise Mismatch(f"tick {k}, actuator `{a}`: interpreter {want[a]!r}, "
                                   f"{name} {got[a]!r}")
    return ticks


def diff_program(path: str, ticks: int = 200, seed: int = 0, compilers=None, workdir=None):
    workdir = workdir or tempfile.mkdtemp(prefix="blc-diff-")
    prog, ctrls = build(path, workdir, compilers)
    return run_diff(prog, ctrls, ticks, random.Random(seed))


# ---- the AVR build in simavr (tools/firmware_sim.py: the on-board firmware, one SENSORS frame a
# tick over the serial protocol) -------------------------------------------------------------
def _fmt(t) -> str:
    """struct's code of one scalar type's wire bytes (little-endian, packed)."""
    if isinstance(t, BoolT):
        return "B"
    if isinstance(t, FloatT):
        return "f" if t.bits == 32 else "d"
    st = t if isinstance(t, IntT) else t.storage
    code = {8: "b", 16: "h", 32: "i", 64: "q"}[st.bits]
    return code if st.signed else code.upper()


def pack(t, v) -> bytes:
    """A value as the interpreter holds it, in the serial protocol's wire bytes (its scalars in
    declaration order, little-endian, packed: docs/serial-protocol.md)."""
    import struct
    if isinstance(t, ArrayT):
        return b"".join(pack(t.elem, x) for x in v)
    if isinstance(t, StructT):
        return b"".join(pack(ft, v[n]) for n, ft in t.fields)
    return struct.pack("<" + _fmt(t), int(v) if isinstance(t, BoolT) else v)


def unpack(t, data: bytes, off: int = 0):
    """(value, next offset) of the wire bytes at off: pack's inverse."""
    import struct
    if isinstance(t, ArrayT):
        out = []
        for _ in range(t.n):
            x, off = unpack(t.elem, data, off)
            out.append(x)
        return out, off
    if isinstance(t, StructT):
        out = {}
        for n, ft in t.fields:
            out[n], off = unpack(ft, data, off)
        return out, off
    f = "<" + _fmt(t)
    (v,) = struct.unpack_from(f, data, off)
    return (bool(v) if isinstance(t, BoolT) else v), off + struct.calcsize(f)


def has_f64(prog) -> bool:
    def wide(t):
        if isinstance(t, FloatT):
            return t.bits == 64
        if isinstance(t, ArrayT):
            return wide(t.elem)
        if isinstance(t, StructT):
            return any(wide(ft) for _n, ft in t.fields)
        return False
    return any(wide(t) for _n, t, *_ in prog.sensors + prog.actuators)


def avr_missing() -> str | None:
    """Why the AVR build cannot run here (avr-gcc, simavr), or None."""
    from tools import firmware_sim as fsim
    return fsim.missing()


def _params_text(prog, rnd: random.Random) -> tuple[str, dict]:
    """A parameter file (docs/c-api.md) of random values for some scalar parameters, and those
    values as the interpreter holds them: the firmware compiles them in after P_init."""
    lines, values = [], {}
    for n, t, _v, _s in prog.params:
        if rnd.random() < 0.6 or isinstance(t, (ArrayT, StructT, FloatT)):
            continue
        v = random_value(t, rnd)
        if isinstance(t, BoolT):
            text = "true" if v else "false"
        elif isinstance(t, FixedT):
            text = repr(v / (1 << t.fbits))
        elif isinstance(t, EnumT):
            text = str(v)
        else:
            text = str(v)
        lines.append(f"{n} = {text}")
        values[n] = v
    return "\n".join(lines) + "\n", values


def run_avr(path: str, prog, workdir: str, ticks: int, rnd: random.Random,
            mcu: str = "atmega2560", runner: str | None = None) -> int:
    """The program's on-board firmware (avr-gcc -Os -flto, runtime_c/platform/avr.c) in simavr,
    fed one SENSORS frame a tick, beside the interpreter; random parameters are compiled in (the
    protocol has no frame that changes them). Raises Mismatch at the first actuator that differs.
    Returns the ticks compared."""
    from sim_harness import serial_proto as sp
    from tools import build_target as bt
    from tools import firmware_sim as fsim
    runner = runner or fsim.build_runner(os.path.join(workdir, "simavr"))
    ptext, pvalues = _params_text(prog, rnd)
    pfile = os.path.join(workdir, "fz.params.toml")
    with open(pfile, "w") as f:
        f.write(ptext)
    out = os.path.join(workdir, "avr")
    elf = bt.build_firmware(path, out, mcu, params=pfile if pvalues else None)
    manifest_path = [p for p in os.listdir(out) if p.endswith(".manifest.json")][0]
    sprog = sp.Program.load(os.path.join(out, manifest_path))
    it = Interpreter(prog)
    it.params.update(pvalues)
    sensors = {n: random_value(t, rnd) for n, t, _s in prog.sensors}
    stream, hold = [], 0
    for _k in range(ticks):
        if hold <= 0:
            for n, t, _s in prog.sensors:
                if rnd.random() < 0.7:
                    sensors[n] = random_value(t, rnd)
            hold = rnd.choice([1, 1, 2, 3, 5, 8])
        hold -= 1
        stream.append(copy_value(sensors))
    payloads = [b"".join(pack(t, s[n]) for n, t, _s in prog.sensors) for s in stream]
    assert all(len(p) == sprog.sensors.wire_size for p in payloads)
    got = fsim.run(runner, elf, mcu, sprog, payloads)
    if got["hello"] is None or not sprog.hello_matches(got["hello"]):
        raise Mismatch(f"avr {mcu}: no hello, or the wrong one: {got['hello']!r}")
    if got["acks"] != list(range(len(payloads))):
        raise Mismatch(f"avr {mcu}: answered {len(got['acks'])} of {len(payloads)} ticks "
                       f"(acks {got['acks'][:10]}...)")
    for k, s in enumerate(stream):
        want = it.tick(s)
        off = 0
        data = got["acts"][k]
        for a, t, *_ in prog.actuators:
            v, off = unpack(t, data, off)
            if not same(want[a], v):
                raise Mismatch(f"tick {k}, actuator `{a}`: interpreter {want[a]!r}, "
                               f"avr {mcu} {v!r}")
    return ticks


def copy_value(v):
    if isinstance(v, list):
        return [copy_value(x) for x in v]
    if isinstance(v, dict):
        return {k: copy_value(x) for k, x in v.items()}
    return v


# ---- clang's AddressSanitizer and UndefinedBehaviorSanitizer --------------------------------
SAN_DRIVER = r"""
#include "{P}.h"
#include <stdio.h>
#include <stdlib.h>

static unsigned long long rng = 88172645463325252ull;
static unsigned char next(void)
{{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (unsigned char)(rng >> 24);
}}

/* a sensor byte: half of them 0x00, 0xFF, 0x7F or 0x80, so whole values are often the limits of
 * their type (0x7FFF, 0x8000, -1, 0 as an i16 little-endian), and floats often have an exponent
 * of all ones (infinities and NaN) or of zero (zeros and subnormals); the rest any byte */
static unsigned char sensor_byte(void)
{{
    static const unsigned char edge[4] = {{0x00, 0xFF, 0x7F, 0x80}};
    unsigned char k = next();
    return k & 4 ? next() : edge[k & 3];
}}

/* random bytes in the sensors every few ticks (out-of-range bools and enums, NaN and infinities
 * in floats, extreme integers) and in one parameter byte now and then */
int main(int argc, char **argv)
{{
    static {P}_state st;
    static {P}_sensors in;
    static {P}_actuators out;
    long n = argc > 1 ? atol(argv[1]) : 20000, k;
    unsigned long sum = 0;
    size_t j;
    if (argc > 2) rng += strtoull(argv[2], NULL, 10) * 0x9E3779B97F4A7C15ull;
    {P}_init(&st);
    for (k = 0; k < n; k++) {{
        if (k % 7 == 0) {{
            unsigned char *p = (unsigned char *)&in;
            for (j = 0; j < sizeof in; j++) p[j] = sensor_byte();
        }}
        if (k % 500 == 499) {{
            unsigned char *p = (unsigned char *){P}_params_of(&st);
            p[next() % sizeof(*{P}_params_of(&st))] = next();
        }}
        {P}_tick(&st, &in, &out);
        {{
            unsigned char *o = (unsigned char *)&out;
            for (j = 0; j < sizeof out; j++) sum = sum * 31u + o[j];
        }}
    }}
    printf("%lu\n", sum);
    return 0;
}}
"""


def sanitizers_missing() -> str | None:
    """Why clang's sanitizers cannot run here, or None."""
    import subprocess
    if shutil.which("clang") is None:
        return "clang is not installed"
    with tempfile.TemporaryDirectory() as d:
        c = os.path.join(d, "m.c")
        with open(c, "w") as f:
            f.write("int main(void) { return 0; }\n")
        if subprocess.run(["clang", "-fsanitize=address,undefined", c, "-o", os.path.join(d, "m")],
                          capture_output=True).returncode != 0:
            return "clang's sanitizer runtime (libclang-rt-14-dev) is not installed"
    return None


def sanitize(path: str, prog, workdir: str, ticks: int, seed: int) -> int:
    """The program's C under clang -fsanitize=address,undefined, ticked `ticks` times on random
    sensor and parameter bytes; raises Mismatch with the first report. Returns the ticks run."""
    import subprocess
    from blc.emit_c import emit
    d = os.path.join(workdir, "san")
    os.makedirs(d, exist_ok=True)
    c, h = emit(prog, f"{prog.name}.h", path)
    srcs = [os.path.join(d, f"{prog.name}.c"), os.path.join(d, "main.c")]
    with open(srcs[0], "w") as f:
        f.write(c)
    with open(os.path.join(d, f"{prog.name}.h"), "w") as f:
        f.write(h)
    with open(srcs[1], "w") as f:
        f.write(SAN_DRIVER.format(P=prog.name))
    inc = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
        __file__)))), "runtime_c", "include")
    exe = os.path.join(d, "san")
    p = subprocess.run(["clang", "-std=c99", "-g", "-O1", "-fsanitize=address,undefined",
                        "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-I" + inc,
                        "-I" + d, *srcs, "-o", exe], capture_output=True, text=True)
    if p.returncode != 0:
        raise Mismatch(f"clang -fsanitize=address,undefined failed:\n{p.stderr[-2000:]}")
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1")
    r = subprocess.run([exe, str(ticks), str(seed)], capture_output=True, text=True, env=env,
                       timeout=300)
    if r.returncode != 0 or "runtime error" in r.stderr or "Sanitizer" in r.stderr:
        raise Mismatch(f"sanitizer report (exit {r.returncode}):\n{r.stderr[-3000:]}")
    return ticks
