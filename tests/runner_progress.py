"""make test's progress: a line as each group of tests starts (`[3/10] tests/sim: 45 tests,
312 s elapsed, 120 of 973 done`), and at the end the time each group took.

A group is a folder under tests/ (tests/sim, tests/walk, ...); the files directly in tests/ are
one group. One line a group keeps a CI log short; under pytest-xdist a group's line comes when
its first test starts on any worker, once.
"""
from __future__ import annotations

import os
import time


def group_of(nodeid: str) -> str:
    path = nodeid.split("::")[0]
    parts = path.split("/")
    if len(parts) > 2 and parts[0] == "tests":
        return "/".join(parts[:2])
    return "tests/*.py" if parts[0] == "tests" and len(parts) == 2 else parts[0]


class GroupProgress:
    def __init__(self, config):
        self.config = config
        self.t0 = time.perf_counter()
        self.groups: dict[str, int] = {}       # group -> its number of tests, in run order
        self.started: dict[str, float] = {}
        self.last: dict[str, float] = {}       # group -> when its last test finished
        self.spent: dict[str, float] = {}      # group -> seconds its tests ran (setup + call + teardown)
        self.done = 0
        self.total = 0

    def pytest_collection_finish(self, session):
        for item in session.items:
            g = group_of(item.nodeid)
            self.groups[g] = self.groups.get(g, 0) + 1
        self.total = len(session.items)

    def pytest_runtest_logstart(self, nodeid, location):
        g = group_of(nodeid)
        if g in self.started or not self.groups:
            return
        self.started[g] = time.perf_counter()
        k = list(self.groups).index(g) + 1 if g in self.groups else len(self.started)
        el = time.perf_counter() - self.t0
        n = self.groups.get(g, 0)
        self.say(f"[{k}/{len(self.groups)}] {g}: {n} test{'' if n == 1 else 's'}, {el:.0f} s "
                 f"elapsed, {self.done} of {self.total} done")

    def pytest_runtest_logreport(self, report):
        g = group_of(report.nodeid)
        self.spent[g] = self.spent.get(g, 0.0) + report.duration
        if report.when == "teardown":
            self.done += 1

    def pytest_terminal_summary(self, terminalreporter):
        if not self.spent:
            return
        parts = [f"{g} {s:.0f} s" for g, s in sorted(self.spent.items(), key=lambda kv: -kv[1])]
        terminalreporter.write_line("time by group (setup + call + teardown): " + ", ".join(parts))

    def say(self, text: str) -> None:
        tr = self.config.pluginmanager.get_plugin("terminalreporter")
        if tr is None:
            return
        if tr._tw.width_of_current_line:     # after -q's dots: a line of its own
            tr._tw.line()
        tr.write_line(text)


def register(config) -> None:
    if os.environ.get("BLC_TEST_PROGRESS", "1") != "0" and not hasattr(config, "workerinput"):
        config.pluginmanager.register(GroupProgress(config), "blc-group-progress")
