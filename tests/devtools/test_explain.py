"""`blc explain`: who wrote an instance's inputs in one tick, what was suppressed and by whom."""
import ctypes

import pytest

from blc.binding import load
from blc.cli import main
from sim_harness import trace as T

from .conftest import PROGRAMS

NET = str(PROGRAMS / "net.bl")


@pytest.fixture(scope="module")
def net_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("explain")
    c = load(NET, str(d / "build"), trace=True)
    log = T.TraceLog(c.man)
    log.attach(c.lib, ctypes.addressof(c._state))
    for t in range(10):
        c.tick(a=t, b=100 + t, trig=(t == 3))
        log.tick(bytes(c.sensors), bytes(c.actuators))
    return log.write_csv(str(d / "trace.csv"))


def explain(capsys, csv, tick, inst):
    rc = main(["explain", NET, "--trace", csv, "--tick", str(tick), "--instance", inst])
    out, err = capsys.readouterr()
    return rc, out, err


def test_winner_by_priority(net_csv, capsys):
    rc, out, _ = explain(capsys, net_csv, 1, "Sink")
    assert rc == 0
    assert "v: i16\n      got 101 from sensor b\n      won b @20\n" in out
    assert "t: bool\n      got false from sensor trig\n" in out
    assert "o: i16\n      sent 101\n      -> out1 @3: delivered (won); out1 = 101" in out


def test_suppressed_and_by_whom(net_csv, capsys):
    _rc, out, _ = explain(capsys, net_csv, 3, "Sink")
    assert "got -1 from suppress by Ctl.s\n" in out       # the suppressor's own message
    assert "the controller's message took the place of the stream" in out
    _rc, out, _ = explain(capsys, net_csv, 5, "Sink")
    assert "nothing arrived: the port kept its value" in out
    assert "window open (opened at tick 3, open through 6)" in out     # win = 4 ticks
    assert "-> out1 @3: it sent nothing; nothing arrived there; out1 = -1" in out
    assert "window open (opened at tick 4, open through 5)" in out     # the delayed node


def test_outputs_lost_and_controlled(net_csv, capsys):
    _rc, out, _ = explain(capsys, net_csv, 1, "Src[2]")
    # it sent (a = 1, plus its index), so it lost for sure
    assert "y: i16\n      sent 3\n      -> Sink.v @10: lost to b @20\n" in out
    assert "-> outs[0] @1: combined by resolve max at @1 (the first sender was Src[0].z)" in out
    _rc, out, _ = explain(capsys, net_csv, 3, "Ctl")
    assert "s: i16\n      sent -1\n" in out
    assert "controls suppress node 0 on Sink.v for win ticks: its message took the place" in out
    # 30 ms at 100 Hz: ticks 3, 4, 5
    assert "controls inhibit node 1 on Src[1].y for 30 ms: window open through tick 5" in out
    _rc, out, _ = explain(capsys, net_csv, 4, "Src[1]")
    assert "y: i16\n      sent 5\n      nothing left the output (inhibited)\n" in out
    assert ("node: inhibit by Ctl.busy for 30 ms (node 1, line 44): window open (opened at tick 3,"
            " open through 5); it discarded the stream") in out
    assert "-> Sink.v @10: its message did not leave the output; nothing arrived there" in out


def test_over_the_trace_who_won_with_which_values(net_csv, capsys):
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "Sink"])
    out, _err = capsys.readouterr()
    assert rc == 0
    assert out.startswith("Sink over ticks 0..9 (10 ticks, 0.00 s .. 0.09 s)\n")
    assert ("    v: i16\n"
            "      b @20: won 6 ticks, values 100 .. 109 (6 distinct)\n"
            "      Src[0].y @10: won 0 ticks\n") in out
    assert "      suppress by Ctl.s: won 1 tick, values -1\n" in out
    assert "      nothing arrived: 3 ticks\n" in out
    assert "      winner from tick: 0 b (100), 3 suppress by Ctl.s (-1), 4 nothing, 7 b (107)\n" in out
    assert "      node 0 suppress by Ctl.s for win ticks: open 4 of 10 ticks: 3..6\n" in out
    assert "      trig @0: won 10 ticks, values false, true\n" in out
    assert "      sent in 7 of 10 ticks, values -1 .. 109 (7 distinct)\n" in out
    assert "      -> out1 @3: won 7 ticks\n" in out


def test_over_a_range_and_the_limit(net_csv, capsys):
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "Src[1]", "--ticks", "2:6"])
    out, _err = capsys.readouterr()
    assert rc == 0 and out.startswith("Src[1] over ticks 2..6 (5 ticks")
    assert "      a @0: won 5 ticks, values 2 .. 6 (5 distinct)\n" in out
    # the inhibitor held y back in 3..5: it left in ticks 2 and 6, into Sink.v's resolve, where
    # b @20 won; z went into outs[*]'s resolve max every tick, Src[0].z first
    assert "      -> Sink.v @10: won 0 ticks, combined by resolve sum in 0 ticks\n" in out
    assert "      -> outs[0] @1: won 0 ticks, combined by resolve max in 5 ticks\n" in out
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "outs[0]"])
    _out, err = capsys.readouterr()
    assert rc == 1 and "no behavior `outs`" in err
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "Sink", "--limit", "2"])
    out, _err = capsys.readouterr()
    assert ("winner from tick: 0 b (100), 3 suppress by Ctl.s (-1), ... (2 more; --limit N shows "
            "more)\n") in out
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "Ctl"])
    out, _err = capsys.readouterr()
    assert "controls inhibit node 1 on Src[1].y: open 3 of 10 ticks: 3..5\n" in out
    assert "controls suppress node 2 on out1: open 2 of 10 ticks: 4..5\n" in out   # delayed


def test_values_shown_as_bl_writes_them():
    from blc.explain import show
    from blc.types import BoolT, EnumT, FixedT, IntT
    assert show(FixedT(8, 8), "-384") == "-1.5"
    assert show(EnumT("Gait", ("tripod", "wave")), "1") == "wave"
    assert show(BoolT(), "0") == "false"
    assert show(IntT(16, True), "-7") == "-7"
    assert show(IntT(16, True), "") == ""


@pytest.mark.parametrize("inst,tick,msg", [
    ("Src", 1, "`Src` has 3 instances"), ("Nope", 1, "no behavior `Nope`"),
    ("Sink[0]", 1, "not replicated"), ("Sink", 99, "outside the trace"), ("3x", 1, "not an")])
def test_user_errors(net_csv, capsys, inst, tick, msg):
    rc, _out, err = explain(capsys, net_csv, tick, inst)
    assert rc == 1 and msg in err and err.count("\n") == 1


@pytest.mark.parametrize("args,msg", [
    (["--ticks", "5:20"], "ticks 5..20 are not in the trace (ticks 0..9)"),
    (["--ticks", "a-b"], "--ticks `a-b` is not A:B"),
    (["--ticks", "1:2", "--tick", "1"], "not both")])
def test_range_errors(net_csv, capsys, args, msg):
    rc = main(["explain", NET, "--trace", net_csv, "--instance", "Sink"] + args)
    _out, err = capsys.readouterr()
    assert rc == 1 and msg in err and err.count("\n") == 1


def test_a_wrong_instance_lists_the_valid_ones(net_csv, capsys):
    _rc, _out, err = explain(capsys, net_csv, 1, "Snk")
    assert "no behavior `Snk` in net; did you mean `Sink`?" in err
    assert "its instances: Src[0..2], Sink, Ctl" in err
    _rc, _out, err = explain(capsys, net_csv, 1, "Src[3]")
    assert "`Src` has 3 instances: name one, `Src[0]` .. `Src[2]`" in err


def test_the_docs_example_names_an_instance_of_walk():
    import pathlib
    import re

    from blc.driver import compile_ir
    root = pathlib.Path(__file__).resolve().parent.parent.parent
    prog, rep = compile_ir(str(root / "controllers" / "walk.bl"))
    assert prog is not None, rep.render()
    have = {(b.name, i) for b in prog.behaviors
            for i in (range(b.count) if b.replicated else [None])}
    for doc in ("README.md", "docs/editors.md"):
        for name, idx in re.findall(r"--instance '(\w+)(?:\[(\d+)\])?'",
                                    (root / doc).read_text()):
            assert (name, int(idx) if idx else None) in have, f"{doc}: {name}[{idx}]"
