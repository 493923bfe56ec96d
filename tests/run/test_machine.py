"""Section 8.2: machines: entry, during, transitions, after (from a parameter, in ms), re-entry."""


def test_machine_trace_by_hand(build):
    c = build("machine")
    plan = {2: dict(go=True), 4: dict(touch=77), 11: dict(go=True), 15: dict(go=True),
            22: dict(go=True, touch=-4)}
    want = {0: 120, 1: 20, 2: 2340, 3: 50, 4: 5670, 5: 10, 6: 20, 7: 20, 8: 20, 9: 20,
            10: 280, 11: 980, 12: 0, 13: 10, 14: 20, 15: 2340, 16: 50, 17: 50, 18: 540,
            19: 50, 20: 50, 21: 540, 22: 5670, 23: 10, 24: 20, 25: 20, 26: 20, 27: 20, 28: 280}
    lasts = []
    for t in range(29):
        s = dict(go=False, touch=0)
        s.update(plan.get(t, {}))
        out = c.tick(**s)
        assert out["log"] == want[t], t
        lasts.append(out["last"])
    assert lasts[3:5] == [0, 77] and lasts[21:23] == [77, -4]
    c.set_param("wt", 4)             # in Wait since tick 28: leaves when time in state is 4
    got = [c.tick(go=False, touch=0)["log"] for _ in range(5)]
    assert got == [0, 0, 0, 10, 20]


def test_initial_state_after_and_zero_after(build):
    c = build("machine")
    assert [c.tick()["first"] for _ in range(12)] == [1, 1, 1, 2] * 3


def test_initial_state_after_5_leaves_in_tick_5(build):
    c = build("machine")
    got = [c.tick(go=False, touch=0)["log"] for _ in range(7)]
    assert got == [120, 20, 20, 20, 20, 280, 0]
