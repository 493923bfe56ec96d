"""make eval's and make bench's progress: what runs, n of N, elapsed; a line at a time in a log."""
import io
import re

import pytest

from sim_harness import engine


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_a_batch_says_how_far_it_is_ten_lines_in_a_log():
    out = io.StringIO()
    bar = engine.Progress(40, "eval", stream=out)
    for k in range(40):
        bar.update(k != 7, f"slope seed {k}")
    lines = out.getvalue().splitlines()
    assert len(lines) == 11, lines                 # the first run, then every 10%, not every run
    assert lines[0].startswith("eval: 1/40 runs, 0 failed, ")
    assert re.fullmatch(r"eval: 4/40 runs, 0 failed, \d+ s, ETA \d+ s \(last done: slope seed 3\)",
                        lines[1]), lines[1]
    assert lines[2].startswith("eval: 8/40 runs, 1 failed, ")
    assert lines[-1].startswith("eval: 40/40 runs, 1 failed, ")
    assert lines[-1].endswith("(last done: slope seed 39)")


def test_on_a_terminal_one_line_redrawn():
    out = Tty()
    bar = engine.Progress(3, "eval", stream=out)
    for k in range(3):
        bar._last_draw = -1.0                      # as if 0.2 s had passed between runs
        bar.update(True, f"flat seed {k}")
    bar.close()
    text = out.getvalue()
    assert text.count("\r") == 3 and text.count("\n") == 1 and text.endswith("\n")
    assert "\reval: 3/3 runs, 0 failed" in text and "(last done: flat seed 2)" in text


def test_jobs_by_name():
    assert engine.job_name({"id": "slope", "x": -20, "seed": 3, "T": 20}) == "slope -20 seed 3"
    assert engine.job_name({"group": "flat", "seed": 0}) == "flat seed 0"
    assert engine.job_name(5) == ""


def test_run_jobs_reports_each_job_by_name(capsys):
    jobs = [{"id": "flat", "seed": s} for s in range(3)]
    assert engine.run_jobs(_seed, jobs, workers=1, label="eval") == [0, 1, 2]
    err = capsys.readouterr().err
    assert "eval: 3/3 runs, 0 failed" in err and "(last done: flat seed 2)" in err


def _seed(job):
    return job["seed"]


def test_steps_one_line_each():
    out = io.StringIO()
    s = engine.Steps(2, "firmware", stream=out)
    s.start("avr-gcc walk.bl for the atmega2560")
    s.start("200 ticks in simavr")
    assert re.fullmatch(r"firmware 1/2: avr-gcc walk.bl for the atmega2560, \d+ s elapsed\n"
                        r"firmware 2/2: 200 ticks in simavr, \d+ s elapsed\n", out.getvalue())


def test_make_bench_says_which_measurement_runs(capsys):
    pytest.importorskip("mujoco")
    from sim_harness.__main__ import main
    assert main(["bench", "--program", "controllers/tripod.bl", "--duration", "0.2",
                 "--repeat", "2"]) == 0
    err = capsys.readouterr().err.splitlines()
    steps = [x for x in err if x.startswith("bench ")]
    assert [x.split(":")[0] for x in steps] == ["bench 1/4", "bench 2/4", "bench 3/4", "bench 4/4"]
    assert "round 2 of 2: MuJoCo alone" in steps[2]
    assert all(re.search(r", \d+ s elapsed$", x) for x in steps)
