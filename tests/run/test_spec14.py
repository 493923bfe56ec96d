"""Issue 14's spec gaps, each decided in docs/language.md: these tests hold blc to it."""
import pytest

from blc.binding import load
from blc.driver import compile_ir
from tests.run.conftest import WithInterpreter


def _load(tmp_path, name, text):
    d = tmp_path / name
    d.mkdir()
    (d / "p.bl").write_text(f"program {name};\n" + text)
    return WithInterpreter(load(str(d / "p.bl"), str(d)), str(d / "p.bl"))


def _diags(tmp_path, text):
    (tmp_path / "q.bl").write_text(text)
    prog, rep = compile_ir(str(tmp_path / "q.bl"))
    return prog, [d.code for d in rep.diags]


COUNTER = """
module M {flags} {{
  behavior Mb {{ out n: u16; var r: u16 = 0; always {{ r += 1; send n(r); }} }}
}}
actuator n: u16;
wire Mb.n -> n;
"""

REQ = """
behavior {name} {{
  in c: u8;
  out o: bool;
  on c(v) {{ if v == 1 {{ send o(true); }} if v == 2 {{ send o(false); }} }}
}}
sensor {sensor}: u8;
wire {sensor} -> {name}.c;
"""


def test_module_active_wires_are_arbitrated_by_priority(tmp_path):
    text = COUNTER.format(flags="inactive") + REQ.format(name="H", sensor="hi") + \
        REQ.format(name="L", sensor="lo") + REQ.format(name="L2", sensor="lo2") + """
wire H.o -> M.active @ 5;
wire L.o -> M.active @ 1;
wire L2.o -> M.active @ 1;
"""
    c = _load(tmp_path, "prio", text)
    plan = [(1, 2, 0),   # true @5 beats false @1: active from tick 1
            (0, 1, 2),   # true and false @1: false wins, frozen from tick 2
            (0, 1, 0),   # true @1 alone: active again from tick 3
            (0, 0, 0)]
    got = [c.tick(hi=h, lo=l, lo2=l2)["n"] for h, l, l2 in plan]
    assert got == [0, 1, 1, 2]


CTL = """
behavior C {{
  in c: u8;
  on c(v) {{ if v == 1 {{ activate {m}; }} if v == 2 {{ deactivate {m}; }} }}
}}
sensor c: u8;
wire c -> C.c;
"""


def test_activating_an_active_reset_module_does_not_reset_it(tmp_path):
    c = _load(tmp_path, "react", COUNTER.format(flags="reset") + CTL.format(m="M"))
    cmds = [0, 0, 1, 0, 2, 1, 0, 0]
    assert [c.tick(c=k)["n"] for k in cmds] == [1, 2, 3, 4, 5, 5, 1, 2]


def test_a_delayed_message_reaches_a_module_active_at_delivery(tmp_path):
    text = """
module M inactive {
  behavior Rx { in x: i16; out seen: i16; out f: bool; always { send seen(x); send f(fresh(x)); } }
}
behavior Tx { in s: i16; out o: i16; on s(v) { if v != 0 { send o(v); } } }
sensor s: i16;
actuator seen: i16;
actuator f: bool;
wire s -> Tx.s;
wire Tx.o -> Rx.x delayed;
wire Rx.seen -> seen;
wire Rx.f -> f;
""" + CTL.format(m="M")
    c = _load(tmp_path, "dmod", text)
    # 7 sent while M is off, delivered as it runs; 9 delivered while it is off: lost
    plan = [(7, 1), (0, 0), (9, 2), (0, 1), (0, 0)]
    outs = [c.tick(s=s, c=k) for s, k in plan]
    got = [(o["seen"], o["f"]) for o in outs]
    assert got == [(0, False), (7, True), (7, False), (7, False), (7, False)]


def test_a_timer_that_ran_out_as_its_module_froze_expires_when_it_runs_again(tmp_path):
    text = """
module M {
  behavior T {
    in g: bool;
    out ex: u16;
    var n: u16 = 0;
    timer t;
    on g(v) { if v { start t for 2 ticks; } }
    on expire t { n += 1; }
    always { send ex(n); }
  }
}
sensor g: bool;
actuator ex: u16;
wire g -> T.g;
wire T.ex -> ex;
""" + CTL.format(m="M")
    c = _load(tmp_path, "texp", text)
    # started in tick 0 for 2 ticks: runs out at the end of tick 1, the tick M is switched off
    plan = [(True, 0), (False, 2), (False, 0), (False, 1), (False, 0), (False, 0)]
    assert [c.tick(g=g, c=k)["ex"] for g, k in plan] == [0, 0, 0, 0, 1, 1]


@pytest.mark.parametrize("period", ["0", "-5", "p"])
def test_every_below_one_tick_runs_every_tick(tmp_path, period):
    text = f"""
param p: i32 = -3;
behavior E {{ out n: u16; var k: u16 = 0; every {period} ticks {{ k += 1; }} always {{ send n(k); }} }}
actuator n: u16;
wire E.n -> n;
"""
    c = _load(tmp_path, "ev" + period.replace("-", "m"), text)
    assert [c.tick()["n"] for _ in range(4)] == [1, 2, 3, 4]


def test_fixed_point_literal_ties_round_to_even(tmp_path):
    text = """
actuator a: [q8_8; 6];
behavior F { out a: [q8_8; 6];
  always { send a([0.001953125, 0.005859375, -0.001953125, -0.005859375, 0.0029296875,
                   0.1]); } }
wire F.a -> a;
"""
    c = _load(tmp_path, "ties", text)
    # 1/512 and 3/512 are halfway between steps of 1/256: to the even count; 0.75/256 and
    # 0.1 (25.6/256) to the nearest
    assert c.tick()["a"] == [0, 2, 0, -2, 1, 26]


def test_literal_expressions_under_as(tmp_path):
    text = """
actuator a: i64;
actuator b: u8;
actuator d: u16;
actuator e: i16;
behavior X { out a: i64; out b: u8; out d: u16; out e: i16;
  always { send a((2147483647 + 1) as i64); send b(300 as u8); send d(-1 as u16);
           send e(0xFFFF as i16); } }
wire X.a -> a;
wire X.b -> b;
wire X.d -> d;
wire X.e -> e;
"""
    out = _load(tmp_path, "asl", text).tick()
    assert (out["a"], out["b"], out["d"], out["e"]) == (2147483648, 44, 65535, -1)


@pytest.mark.parametrize("decl,ok", [
    ("const A: i8 = -128;", True),
    ("const A: i8 = -129;", False),
    ("const A: i16 = 0xFFFF;", False),    # a literal is a number, not a bit pattern
    ("const A: i16 = 0x7FFF;", True),
    ("const A: i16 = -0x8000;", True),
    ("const A: u16 = 0xFFFF;", True),
])
def test_literals_are_numbers_not_bit_patterns(tmp_path, decl, ok):
    prog, codes = _diags(tmp_path, decl)
    assert (prog is not None) == ok and (ok or "BL0203" in codes)


def test_one_point_zero_as_q1_15_saturates_with_a_warning(tmp_path):
    prog, codes = _diags(tmp_path, "const G: q1_15 = 1.0;\nconst H: q1_15 = -1.0;")
    assert prog is not None and codes == ["BL0905"]
    prog, codes = _diags(tmp_path, "const G: q1_15 = 1.001;")
    assert prog is None and "BL0203" in codes
    text = """
actuator g: q1_15;
behavior B { out g: q1_15; always { send g(1.0); } }
wire B.g -> g;
"""
    assert _load(tmp_path, "q115", text).tick()["g"] == 32767


def test_a_tick_reads_one_reading_of_the_sensors(tmp_path):
    text = """
sensor s: i16;
actuator a: i16;
behavior B { in x: i16; out o: i16; on x(v) { send o(v * 2); } }
wire s -> B.x;
wire B.o -> a;
"""
    c = _load(tmp_path, "latch", text)
    assert c.tick(s=5)["a"] == 10
    c.sensors.s = 9          # between ticks: nothing reads it until the next tick
    assert c.outputs()["a"] == 10
    assert c.tick()["a"] == 18


def test_a_network_loop_variable_has_its_bounds_type(tmp_path):
    text = """
const N: u8 = 3;
sensor s: [u8; 3];
actuator a: [u8; 3];
behavior B[N] { in x: u8; out o: u8; on x(v) { send o(v + index); } }
for i in 0..N {
  wire s[i] -> B[(i + 1) % N].x;
  wire B[i].o -> a[i];
}
"""
    prog, codes = _diags(tmp_path, text)
    assert prog is not None and codes == [], codes
    c = _load(tmp_path, "netu8", text)
    assert c.tick(s=[10, 20, 30])["a"] == [30, 11, 22]


def test_a_bad_network_wire_gives_no_unwired_port_warning(tmp_path):
    text = """
const K: i16 = 1;
sensor s: i16;
behavior B[1] { in x: i16; out o: i16; on x(v) { send o(v); } }
actuator a: i16;
for i in 0..1 { wire s -> B[i % K].x; }
wire B[0].o -> a;
"""
    prog, codes = _diags(tmp_path, text)
    assert prog is None and "BL0201" in codes and "BL0901" not in codes, codes


def test_bytes_outside_a_type_give_one_result_on_every_compiler(tmp_path):
    # section 7: a bool byte of 2 or an enum byte of 7 is the caller's error; the C does nothing
    # undefined with it and computes the same from it on gcc, clang and tcc
    import ctypes
    import shutil
    from blc.binding import load
    text = """program oob at 100 hz;
enum E { A, B, C }
sensor b: bool;
sensor e: E;
actuator x: u8;
actuator y: u8;
actuator z: [bool; 3];
actuator v: E;
behavior B { in b: bool; in e: E; out x: u8; out y: u8; out z: [bool; 3]; out v: E;
  always { send x(b as u8); send y(e as u8); send z([b == true, !b, e == E.C]); send v(e); } }
wire b -> B.b;
wire e -> B.e;
wire B.x -> x;
wire B.y -> y;
wire B.z -> z;
wire B.v -> v;
"""
    (tmp_path / "oob.bl").write_text(text)
    seen = {}
    for cc in ("gcc", "clang", "tcc"):
        if shutil.which(cc) is None:
            continue
        c = load(str(tmp_path / "oob.bl"), str(tmp_path / cc), cc=cc)
        got = []
        for b, e in ((2, 7), (255, 3), (1, 2), (0, 0)):
            c.sensors.b, c.sensors.e = b, e
            c._tick(ctypes.addressof(c._state), ctypes.addressof(c.sensors),
                    ctypes.addressof(c.actuators))
            a = c.actuators
            got.append((a.x, a.y, tuple(a.z.v), a.v))
        seen[cc] = got
    assert len(seen) >= 2 and len(set(map(tuple, seen.values()))) == 1, seen
    # values of the type are what the language says
    assert seen["gcc"][2:] == [(1, 2, (1, 0, 1), 2), (0, 0, (0, 1, 0), 0)]
