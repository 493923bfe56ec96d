"""Traces of a BL_TRACE build: deliveries and windows per tick, VCD and CSV, replay bit for bit."""
import ctypes
import re

import pytest

from blc.binding import load
from sim_harness import trace as T

from .conftest import PROGRAMS

RUN_PROGRAMS = PROGRAMS.parent.parent / "run" / "programs"


@pytest.fixture(scope="module")
def net_log(tmp_path_factory):
    """net.bl for 10 ticks, trig sending at tick 3 only (tests/run/test_suppress.py's model)."""
    c = load(str(PROGRAMS / "net.bl"), str(tmp_path_factory.mktemp("net")), trace=True)
    log = T.TraceLog(c.man)
    log.attach(c.lib, ctypes.addressof(c._state))
    for t in range(10):
        c.tick(a=t, b=100 + t, trig=(t == 3))
        log.tick(bytes(c.sensors), bytes(c.actuators))
    return log


def column(log, name):
    return [r[name] for r in log.rows()]


def test_who_won_each_tick(net_log):
    # Sink.v: b @20 beats Src[*].y @10; Ctl.s at tick 3 opens a 4-tick window, 3..6, in which
    # only the suppressor's own message (tick 3) arrives
    assert column(net_log, "d:Sink.v") == ["b"] * 3 + ["suppress by Ctl.s", "", "", ""] + ["b"] * 3
    # Src[1].y, an output: inhibited by Ctl.busy for 30 ms = 3 ticks, 3..5
    assert column(net_log, "d:Src[1].y") == ["self"] * 3 + [""] * 3 + ["self"] * 4
    # out1: the delayed suppressor sees tick 3's message at 4 and holds 2 ticks, 4..5
    assert column(net_log, "d:out1") == (["Sink.o"] * 4 + ["suppress by Ctl.s", "", ""]
                                         + ["Sink.o"] * 3)
    assert column(net_log, "a:out1") == [100, 101, 102, -1, -1, -1, -1, 107, 108, 109]
    assert column(net_log, "s:trig") == [0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    assert column(net_log, "d:outs[1]") == ["Src[0].z"] * 10     # resolve max: the first wire


def test_the_values_delivered(net_log):
    # b's reading, then the suppressor's -1 at tick 3, nothing while its window is open
    assert column(net_log, "v:Sink.v") == [100, 101, 102, -1, "", "", "", 107, 108, 109]
    assert column(net_log, "v:Sink.t") == [0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    assert column(net_log, "v:outs[1]") == [2] * 10                # resolve max over Src[i].z
    assert column(net_log, "v:Src[1].y") == [1, 2, 3, "", "", "", 7, 8, 9, 10]   # a + index, inhibited 3..5


def test_csv_and_vcd(net_log, tmp_path):
    csv_path, vcd_path = net_log.write(str(tmp_path))
    rows = T.read_csv(csv_path)
    assert len(rows) == 10 and rows[3]["d:Sink.v"] == "suppress by Ctl.s"
    assert list(rows[0])[:4] == ["tick", "s:a", "s:b", "s:trig"]
    vcd = open(vcd_path).read()
    head, body = vcd.split("$enddefinitions $end\n")
    ids = {}     # a sink's name is in `delivered` (who) and in `values` (what): the first
    for vid, name in re.findall(r"\$var \w+ \d+ (\S+) (\S+) \$end", head):
        ids.setdefault(name, vid)
    values = head.split("$scope module values $end\n")[1].split("$upscope")[0]
    vals = dict(x[::-1] for x in re.findall(r"\$var wire 32 (\S+) (\S+) \$end", values))
    assert {"a", "b", "trig", "out1", "outs_0", "Sink__v", "Src_1__y"} <= set(ids)
    assert "$timescale 1 us $end" in head and "Sink.v: 1=b," in head
    assert rows[3]["v:Sink.v"] == "-1" and rows[4]["v:Sink.v"] == ""
    times = [int(x) for x in re.findall(r"^#(\d+)$", body, re.M)]
    assert times == sorted(times) and times[0] == 0 and times[-1] == 90000
    # Sink.v is 200 + node 0 at tick 3 (30 ms), nothing at 40 ms
    parts = re.split(r"^#(\d+)\n", body, flags=re.M)[1:]
    at = dict(zip(parts[::2], parts[1::2]))
    assert f"b{200:b} {ids['Sink__v']}\n" in at["30000"]
    assert f"b0 {ids['Sink__v']}\n" in at["40000"]
    # its value: b's 102 at 20 ms, the suppressor's -1 (32 bits) at 30 ms, none (x) at 40 ms
    assert f"b{102:b} {vals['Sink__v']}\n" in at["20000"]
    assert f"b{(1 << 32) - 1:b} {vals['Sink__v']}\n" in at["30000"]
    assert f"bx {vals['Sink__v']}\n" in at["40000"]


def test_replay_equals_the_run_bit_for_bit(tmp_path):
    """A simulated episode with sensor noise, traced; its sensors through the C alone."""
    pytest.importorskip("mujoco")
    from sim_harness.loop import Episode, Scenario
    ctl = T.traced(str(PROGRAMS / "reflex.bl"), str(tmp_path / "build"))
    Episode(ctl, Scenario("wall", {}, seed=3, noise=1.0)).run(1.5)
    log = ctl.log
    assert len(log.sensors) == 150
    csv_path, _vcd = log.write(str(tmp_path / "run"))
    rows = T.read_csv(csv_path)
    states = {r["state:Leg[0]"] for r in rows}
    assert states == {"Down", "Up"}                               # the legs stepped
    assert any(r["d:beta[0]"] == "suppress by Back.beta" for r in rows)  # a whisker flip
    plain = load(str(PROGRAMS / "reflex.bl"), str(tmp_path / "plain"))   # no BL_TRACE
    assert T.replay_bytes(plain, log.sensors) == log.actuators
    assert T.replay_mismatches(plain, rows) == []
    # the replay is not vacuous: other sensors give other actuators
    rows[40]["s:force_beta[2]"] = "1000"
    rows[41]["s:whisker[0]"] = "1"
    assert T.replay_mismatches(plain, rows) != []


def test_windows_timers_modules_and_sends_per_tick(tmp_path):
    c = load(str(RUN_PROGRAMS / "trace_events.bl"), str(tmp_path / "b"), trace=True)
    log = T.TraceLog(c.man)
    log.attach(c.lib, ctypes.addressof(c._state))
    for t in range(8):
        c.tick(go=(t == 0))
        log.tick(bytes(c.sensors), bytes(c.actuators))
    # the module is requested in tick 0 and runs from tick 1
    assert column(log, "m:M") == [0, 1, 1, 1, 1, 1, 1, 1]
    # the inhibition window opened in tick 0 covers ticks 0..2
    assert column(log, "w:0:inhibit level by Boss.halt") == [3, 2, 1, 0, 0, 0, 0, 0]
    # Pulse's every-4 rule runs in its ticks 0 and 4 (ticks 1 and 5): t runs 2 ticks
    assert column(log, "t:Pulse.t") == [0, 1, 0, 0, 0, 1, 0, 0]
    assert column(log, "o:Pulse.v") == ["", 7, "", -1, "", 7, "", -1]
    assert column(log, "o:Boss.halt") == [1, "", "", "", "", "", "", ""]
    text = open(log.write_vcd(str(tmp_path / "t.vcd"))).read()
    assert "$scope module windows $end" in text and "$scope module timers $end" in text


def test_the_vcd_comes_with_the_state_names_for_gtkwave(tmp_path):
    c = load(str(RUN_PROGRAMS / "machine.bl"), str(tmp_path / "b"), trace=True)
    log = T.TraceLog(c.man)
    log.attach(c.lib, ctypes.addressof(c._state))
    for _t in range(3):
        c.tick()
        log.tick(bytes(c.sensors), bytes(c.actuators))
    vcd = log.write_vcd(str(tmp_path / "t.vcd"))
    machines = [i for i in c.man["trace"]["instances"] if i["states"]]
    assert machines
    for i in machines:
        text = (tmp_path / "t.states" / f"{i['instance']}.txt").read_text()
        assert text.splitlines() == [f"{k:02X} {n}" for k, n in enumerate(i["states"])]
        # the numbers in the VCD are those the filter names
        assert "$scope module states $end" in open(vcd).read()
    assert sorted(p.name for p in (tmp_path / "t.states").iterdir()) == \
        sorted(f"{i['instance']}.txt" for i in machines)
