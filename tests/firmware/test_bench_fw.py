"""bench/firmware.py: the closed loop's readings replayed into the firmware, its figures and profile."""
import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from tools import firmware_sim as fsim  # noqa: E402

why = fsim.missing()
pytestmark = pytest.mark.skipif(why is not None, reason=why or "")


def test_closed_loop_cycles_and_profile(tmp_path, capsys):
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_firmware", os.path.join(ROOT, "bench", "firmware.py"))
    bench_fw = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench_fw)
    out = tmp_path / "res.json"
    assert bench_fw.main(["--program", "controllers/tripod.bl", "--mcu", "atmega328p", "--ticks", "5",
                          "--closed-loop", "0.3", "--faults", "dead-force=LM", "--profile", "4",
                          "--out", str(tmp_path / "b"), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    cl = res["closed_loop"]
    assert cl["ticks"] == 30 and cl["faults"] and cl["terrain"] == "rough"     # 0.3 s at 100 Hz
    assert 0 < cl["cycles_min"] <= cl["cycles_mean"] <= cl["cycles_max"]
    assert res["random"]["ticks"] == 5
    assert res["cycles_max"] == max(cl["cycles_max"], res["random"]["cycles_max"])
    text = capsys.readouterr().out
    assert "over the closed loop" in text and "with a 20% margin < 12800" in text
    # the profile names the program's functions, and its longest tick's cycles add up to at most it
    rows = [ln for ln in text.splitlines() if "cycles in its longest tick" in ln and "closed_loop" in ln]
    assert len(rows) == 4 and any("tripod_" in r or "tick" in r for r in rows)
    assert sum(int(r.split()[1]) for r in rows) <= cl["cycles_max"]
