"""The generated C's contract: layout as the manifest says, no allocation, no globals."""
import json
import pathlib
import shutil
import subprocess

import pytest

from blc.binding import RUNTIME_INCLUDE, compile_to_library, load
from blc.driver import compile_ir
from blc.emit_c import emit
from blc.manifest import manifest

ROOT = pathlib.Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden"
PROGRAMS = ["c_minimal", "network", "numbers", "modules", "machine", "c_legs"]


def _build(name, tmp_path):
    prog, rep = compile_ir(str(GOLDEN / f"{name}.bl"))
    assert prog is not None, rep.render()
    c, h = emit(prog, f"{prog.name}.h", f"{name}.bl")
    (tmp_path / f"{prog.name}.c").write_text(c)
    (tmp_path / f"{prog.name}.h").write_text(h)
    return prog, manifest(prog)


def _offsets_probe(man, prefix):
    lines = ['#include <stdio.h>', '#include <stddef.h>', f'#include "{prefix}.h"',
             "int main(void) {"]
    for sec in ("sensors", "actuators", "params"):
        st = man["c"][sec]
        lines.append(f'    printf("{sec} size %u\\n", (unsigned)sizeof({st}));')
        for f in man[sec]["fields"]:
            lines.append(f'    printf("{sec} {f["name"]} %u\\n", '
                         f'(unsigned)offsetof({st}, {f["name"]}));')
    lines += ["    return 0;", "}"]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", PROGRAMS)
def test_manifest_layout_matches_offsetof(name, tmp_path):
    prog, man = _build(name, tmp_path)
    (tmp_path / "probe.c").write_text(_offsets_probe(man, prog.name))
    exe = tmp_path / "probe"
    r = subprocess.run(["gcc", "-std=c99", f"-I{RUNTIME_INCLUDE}", f"-I{tmp_path}",
                        str(tmp_path / "probe.c"), "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = subprocess.run([str(exe)], capture_output=True, text=True).stdout.split("\n")
    want = []
    for sec in ("sensors", "actuators", "params"):
        want.append(f"{sec} size {man[sec]['size']}")
        want += [f"{sec} {f['name']} {f['offset']}" for f in man[sec]["fields"]]
    assert got[:-1] == want


@pytest.mark.parametrize("name", PROGRAMS)
def test_no_allocation_and_no_mutable_globals(name, tmp_path):
    if shutil.which("nm") is None:
        pytest.skip("nm (binutils) is not installed")
    prog, _man = _build(name, tmp_path)
    obj = tmp_path / "x.o"
    r = subprocess.run(["gcc", "-std=c99", "-O2", f"-I{RUNTIME_INCLUDE}", f"-I{tmp_path}", "-c",
                        str(tmp_path / f"{prog.name}.c"), "-o", str(obj)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    syms = subprocess.run(["nm", str(obj)], capture_output=True, text=True).stdout.split("\n")
    undefined = {line.split()[-1] for line in syms if line.strip().startswith("U ")}
    assert not undefined & {"malloc", "calloc", "realloc", "free"}, undefined
    writable = [line for line in syms if len(line.split()) == 3 and line.split()[1] in "BbDdCG"]
    assert not writable, writable  # read-only tables (r/R) are fine, state is not


def test_two_controllers_in_one_process_are_independent(tmp_path):
    a = load(str(GOLDEN / "c_legs.bl"), str(tmp_path))
    b = load(str(GOLDEN / "c_legs.bl"), str(tmp_path))
    for _ in range(20):
        oa = a.tick(force_beta=[200, 10, 10, 200, 10, 10])
        ob = b.tick(force_beta=[0, 0, 0, 0, 0, 0])
    assert oa["beta"] == [7] * 6 and ob["beta"] == [0] * 6
    b.set_param("lift", 1)
    assert a.get_param("lift") == 300


def test_manifest_is_json_with_a_layout_hash(tmp_path):
    _lib, man, _c = compile_to_library(str(GOLDEN / "c_legs.bl"), str(tmp_path))
    text = json.dumps(man, sort_keys=True)
    assert len(man["layout_hash"]) == 64
    # the hash changes with the layout, not with the defaults
    prog, _ = compile_ir(str(GOLDEN / "network.bl"))
    assert manifest(prog)["layout_hash"] != man["layout_hash"]
    assert json.loads(text) == man


def test_readme_example_runs(tmp_path):
    import re
    text = (ROOT / "README.md").read_text()
    src = re.findall(r"```\n(program blink.*?)```", text, re.S)[0]
    (tmp_path / "blink.bl").write_text(src)
    c = load(str(tmp_path / "blink.bl"), str(tmp_path / "build"))
    outs = [c.tick(button=(t == 3))["led"] for t in range(120)]
    # The button is pressed in tick 3 only: hold runs for 50 ticks (3..52). The every-25 rule
    # runs in ticks 0, 25, 50, 75, 100 and toggles lit to true, false, true, false, true; it
    # sends lit && hold, which is true only in tick 50. The led holds each message.
    assert outs == [False] * 50 + [True] * 25 + [False] * 45


def test_trace_hook_reports_deliveries_and_states(tmp_path):
    c = load(str(GOLDEN / "machine.bl"), str(tmp_path), trace=True)
    events = c.trace()
    c.tick(touch=0, go=False)
    c.tick(touch=0, go=True)       # Stand -> Lift at tick 1
    c.tick(touch=0, go=False)
    assert (0, "state", "Step", "Stand") in events
    assert (1, "state", "Step", "Lift") in events
    assert (1, "deliver", "Step.go", "go") in events
    assert (2, "deliver", "beta", "Step.beta") in events   # Lift sends beta every tick
    assert c.outputs()["beta"] == 600


def test_trace_reports_windows_sends_timers_and_modules(tmp_path):
    c = load(str(ROOT / "tests" / "run" / "programs" / "trace_events.bl"), str(tmp_path / "b"),
             trace=True)
    events = c.trace()
    for t in range(8):
        c.tick(go=(t == 0))
    assert (0, "module", "M", True) in events        # requested in tick 0, active from tick 1
    assert (0, "window", 0, 2) in events             # inhibit opened in tick 0: 2 ticks left
    assert (2, "window", 0, 0) in events and not [e for e in events if e[:2] == (3, "window")]
    # M runs from tick 1: its every-4 rule runs in ticks 1 and 5, starting the timer
    assert (1, "timer", "Pulse", "t", "start") in events
    assert (1, "send", "Pulse.v", 7) in events
    # 2 ticks: true in 1..2; it runs out at the end of tick 2, its on-expire rule runs in tick 3
    assert (2, "timer", "Pulse", "t", "expire") in events
    assert (3, "send", "Pulse.v", -1) in events
    # tick 1 and 2: inhibited; tick 3: the expire message passes
    assert (3, "deliver", "level", "Pulse.v") in events
    assert not [e for e in events if e[1] == "deliver" and e[2] == "level" and e[0] in (1, 2)]
