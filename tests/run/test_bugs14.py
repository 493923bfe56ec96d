"""Issue 14's four bugs: each test failed before its fix (the commit message shows how)."""
import subprocess
import sys

import pytest

from blc.binding import load
from blc.driver import compile_ir
from tests.run.conftest import WithInterpreter


def _load(tmp_path, name, text, cc="gcc"):
    d = tmp_path / name
    d.mkdir()
    (d / "p.bl").write_text(f"program {name};\n" + text)
    return WithInterpreter(load(str(d / "p.bl"), str(d), cc=cc), str(d / "p.bl"))


# ---- 1. a delayed wire into M.active delivers next tick; the request acts the tick after ------
ACTIVE_BY_WIRE = """
sensor go: bool;
actuator n: u16;
behavior Ctl {{ in g: bool; out act: bool; on g(v) {{ if v {{ send act(true); }} }} }}
module M inactive {{
  behavior Mb {{ out n: u16; var r: u16 = 0; always {{ r += 1; send n(r); }} }}
}}
wire go -> Ctl.g;
wire {src} -> M.active{delayed};
wire Mb.n -> n;
"""


@pytest.mark.parametrize("src,delayed,first", [
    ("Ctl.act", "", 1),            # same tick: sent in tick 0, takes effect for tick 1
    ("Ctl.act", " delayed", 2),    # delivered in tick 1, takes effect for tick 2
    ("go", " delayed", 2),         # a delayed sensor: the same
    ("go", "", 1),
])
def test_delayed_wire_into_module_active(tmp_path, src, delayed, first):
    c = _load(tmp_path, "act" + str(abs(hash((src, delayed)))), ACTIVE_BY_WIRE.format(
        src=src, delayed=delayed))
    got = [c.tick(go=True)["n"] for t in range(5)]
    want = [max(0, t - first + 1) for t in range(5)]
    assert got == want


# ---- 2. durations saturate at 0xFFFFFFFF ticks instead of wrapping through 32 bits --------
LONG_TIMER = """
param d: {ty} = {v};
sensor go: bool;
actuator lit: bool;
behavior B {{
  in g: bool;
  out lit: bool;
  timer t;
  on g(x) {{ if x {{ start t for {dur} {unit}; }} }}
  always {{ send lit(t); }}
}}
wire go -> B.g;
wire B.lit -> lit;
"""


@pytest.mark.parametrize("ty,v,dur,unit", [
    ("u32", 2147483648, "d", "ticks"),         # was 1 tick (a negative i32)
    ("u32", 4294967295, "d", "ticks"),
    ("i64", 4294967297, "d", "ticks"),         # was 1 tick (modulo 2^32)
    ("i64", 1 << 40, "d", "ms"),
    ("i32", 1 << 30, "d", "s"),                # 2^30 s at 100 Hz: was the product mod 2^32
    ("u64", (1 << 64) - 1, "d", "s"),
    ("u8", 0, "4294967296", "ticks"),          # a constant i64 literal: was 1 tick
    ("u8", 0, "2147483648", "ms"),
])
def test_long_durations_saturate(tmp_path, ty, v, dur, unit):
    c = _load(tmp_path, f"long_{ty}_{unit}_{len(dur)}", LONG_TIMER.format(
        ty=ty, v=v, dur=dur, unit=unit))
    got = [c.tick(go=(k == 0))["lit"] for k in range(6)]
    assert got == [True] * 6


def test_duration_arithmetic_saturates_in_python_too():
    from blc.check.consteval import ticks_of
    from blc.types import I64, U32
    assert ticks_of(1 << 31, U32, "ticks", 100) == 1 << 31
    assert ticks_of((1 << 32) + 1, I64, "ticks", 100) == 0xFFFFFFFF
    assert ticks_of(-5, I64, "s", 100) == 0
    assert ticks_of(15, I64, "ms", 100) == 2
    assert ticks_of(1 << 40, I64, "ms", 100) == 0xFFFFFFFF


# ---- 3. every accepted program's C compiles warning-free; blc warns instead -----------------
import os  # noqa: E402
import shutil  # noqa: E402

from blc.emit_c import emit  # noqa: E402

STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]
INC = os.path.join(os.path.dirname(__file__), "..", "..", "runtime_c", "include")


def strict_build(tmp_path, text, name="w"):
    """The diagnostics' codes, and each compiler's complaint about the C (empty: none)."""
    d = tmp_path / name
    d.mkdir()
    (d / "p.bl").write_text(f"program {name};\n" + text)
    prog, rep = compile_ir(str(d / "p.bl"))
    codes = [x.code for x in rep.diags]
    if prog is None:
        return codes, None
    c, h = emit(prog, f"{name}.h", "p.bl")
    (d / f"{name}.c").write_text(c)
    (d / f"{name}.h").write_text(h)
    errs = {}
    for cc in ("gcc", "clang", "tcc"):
        if shutil.which(cc) is None:
            continue
        p = subprocess.run([cc, *STRICT, "-I" + INC, "-c", f"{name}.c", "-o", f"{name}-{cc}.o"],
                           cwd=d, capture_output=True, text=True)
        errs[cc] = (p.stdout + p.stderr).strip()
    return codes, errs


WRAP = """
sensor s: i16;
sensor u: u16;
actuator a: bool;
behavior B {{
  in s: i16;
  in u: u16;
  out a: bool;
  var v: u8 = 3;
  always {{ {body} }}
}}
wire s -> B.s;
wire u -> B.u;
wire B.a -> a;
"""


def test_two_lets_of_one_name_in_one_block_is_an_error(tmp_path):
    codes, errs = strict_build(tmp_path, WRAP.format(
        body="let z: i16 = 1; let z: i16 = 2; send a(z > s);"))
    assert errs is None and "BL0102" in codes


def test_a_let_may_shadow_in_an_inner_block_and_not_a_parameter(tmp_path):
    codes, errs = strict_build(tmp_path, WRAP.format(
        body="let z: i16 = 1; if s > 0 { let z: i16 = 2; send a(z > s); } send a(z < s);"),
        "inner")
    assert errs is not None and all(not x for x in errs.values()), errs
    codes, errs = strict_build(tmp_path, "fn f(x: i16) -> i16 { let x: i16 = 2; return x; }\n"
                               + WRAP.format(body="send a(f(s) > 0);"), "fparam")
    assert errs is None and "BL0102" in codes


@pytest.mark.parametrize("body,code", [
    ("let z: i16 = 1; send a(true);", "BL0903"),             # an unused local
    ("let z: i16 = 1; z = 2; send a(true);", "BL0903"),      # set, never read
    ("send a(s > 32767);", "BL0904"),                         # out of the i16's range
    ("send a(32767 < s);", "BL0904"),
    ("send a((v & 8) == 2);", "BL0904"),                      # a mask that cannot equal 2
    ("send a((v | 8) != 2);", "BL0904"),
    ("send a(u >= 0);", "BL0904"),                            # unsigned, always >= 0
    ("send a(u < 0);", "BL0904"),
    ("send a(v > 255);", "BL0904"),
    ("send a((s as i32) > 40000);", "BL0904"),                # widened, still an i16's range
    ("send a((v as u16) <= 255);", "BL0904"),
    ("send a(s == s);", "BL0904"),                            # clang: self-comparison
])
def test_suspicious_code_warns_and_its_c_compiles_clean(tmp_path, body, code):
    codes, errs = strict_build(tmp_path, WRAP.format(body=body))
    assert code in codes
    assert errs is not None and all(not x for x in errs.values()), errs


def test_folded_comparisons_keep_their_value(tmp_path):
    text = WRAP.format(body="send a((s as i32) > 40000 || u >= 0);").replace("program", "")
    c = _load(tmp_path, "folded", text)
    assert [c.tick(s=k, u=k & 0x7FFF)["a"] for k in (0, 5, -7)] == [True] * 3


# ---- 4. a tick's worst-case work is bounded at compile time -------------------------------
LOOP = """
sensor s: i32;
actuator a: i32;
behavior B {{
  in s: i32;
  out a: i32;
  always {{ let acc: i32 = 0; for j in 0..{n} {{ acc += s; }} send a(acc); }}
}}
wire s -> B.s;
wire B.a -> a;
"""


def _cli(tmp_path, text, *args):
    (tmp_path / "p.bl").write_text(text)
    return subprocess.run([sys.executable, "-m", "blc", str(tmp_path / "p.bl"), *args],
                          capture_output=True, text=True)


def test_a_loop_of_two_billion_iterations_is_refused(tmp_path):
    p = _cli(tmp_path, LOOP.format(n=2147483647), "--check")
    assert p.returncode == 1 and "BL0603" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def test_the_limit_is_a_flag_and_the_work_is_in_the_manifest(tmp_path):
    import json
    p = _cli(tmp_path, LOOP.format(n=2_000_000), "--emit", "manifest")
    assert p.returncode == 1 and "BL0603" in p.stderr
    p = _cli(tmp_path, LOOP.format(n=2_000_000), "--emit", "manifest", "--max-tick-work",
             "100000000")
    assert p.returncode == 0, p.stderr
    big = json.loads(p.stdout)["tick_work"]
    p = _cli(tmp_path, LOOP.format(n=10), "--emit", "manifest")
    small = json.loads(p.stdout)["tick_work"]
    assert 2_000_000 * 3 <= big < 2_000_000 * 20 and small < 200
    # ten times the iterations, about ten times the body's share
    p = _cli(tmp_path, LOOP.format(n=100), "--emit", "manifest")
    assert json.loads(p.stdout)["tick_work"] - small == 90 * (big - small) // 1_999_990


def test_nested_loops_and_calls_multiply(tmp_path):
    from blc.check.cost import tick_work
    base = "fn f(x: i32) -> i32 {{ let y: i32 = x; for k in 0..{m} {{ y += k; }} return y; }}\n"
    works = []
    for m in (10, 20):
        (tmp_path / "q.bl").write_text(base.format(m=m) + LOOP.format(n=50).replace(
            "acc += s;", "acc += f(s);"))
        prog, rep = compile_ir(str(tmp_path / "q.bl"))
        assert prog is not None, rep.render()
        works.append(tick_work(prog))
    assert works[1] - works[0] >= 50 * 10 * 3   # ten more iterations inside fifty calls


# ---- found by `make fuzz` (tools/fuzz.py): C that gcc or clang refused with -Werror ---------
@pytest.mark.parametrize("body,code", [
    ("v = v; send a(s > 0);", "BL0906"),                     # clang -Wself-assign
    ("send a(u < (u ^ u));", "BL0904"),                       # gcc folds u ^ u to 0
    ("send a((u & 0) > u);", "BL0904"),
])
def test_fuzz_findings_compile_clean(tmp_path, body, code):
    codes, errs = strict_build(tmp_path, WRAP.format(body=body))
    assert code in codes
    assert errs is not None and all(not x for x in errs.values()), errs


@pytest.mark.parametrize("body", [
    "send a((5 as u64) >= 0);",          # gcc: unsigned >= 0, both sides constant
    "send a((v as u16) > ~(u & 3));",    # gcc -Wsign-compare: promoted complement
    "send a(~v < 3);",
])
def test_more_fuzz_findings_compile_clean(tmp_path, body):
    codes, errs = strict_build(tmp_path, WRAP.format(body=body))
    assert errs is not None and all(not x for x in errs.values()), errs


def test_a_state_whose_during_starts_with_a_let(tmp_path):
    # gcc -pedantic: a label can only be part of a statement (case 0: int16_t l_x = ...)
    text = """
sensor s: i16;
actuator a: i16;
behavior B {
  in x: i16;
  out a: i16;
  machine {
    state S0 { entry { let e: i16 = x; send a(e); } during { let d: i16 = x + 1; send a(d); }
               after 2 ticks -> S0; }
  }
}
wire s -> B.x;
wire B.a -> a;
"""
    codes, errs = strict_build(tmp_path, text, "label")
    assert errs is not None and all(not x for x in errs.values()), errs


def test_a_table_for_an_unread_replicated_input_is_not_emitted(tmp_path):
    # gcc: 'P_B_x_t0' defined but not used (a direct input whose rules never read it)
    text = """
actuator a: i16;
behavior B[3] { in x: i16; out o: i16; always { send o(index as i16); } }
wire B[2].o -> B[0].x delayed;
wire B[1].o -> B[1].x delayed;
wire B[1].o -> B[2].x delayed;
wire B[0].o -> a;
"""
    codes, errs = strict_build(tmp_path, text, "table")
    assert errs is not None and all(not x for x in errs.values()), errs


@pytest.mark.skipif(shutil.which("tcc") is None, reason="tcc is not installed")
def test_a_select_as_the_condition_of_a_select_on_tcc(tmp_path):
    # make fuzz seed 586334018: tcc 0.9.27 computed ((c ? false : false) ? A : B) as A
    text = WRAP.format(body="send a(((s > 0) ? false : false) ? true : (u > 3));").replace(
        "program", "")
    c = _load(tmp_path, "selsel", text, cc="tcc")
    assert [c.tick(s=k, u=k & 7)["a"] for k in (1, 2, 5, 6)] == [False, False, True, True]
