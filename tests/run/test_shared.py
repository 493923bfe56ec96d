"""Section 9: shared module variables."""


def test_writer_sees_its_write_others_previous_tick(build):
    c = build("shared")
    seq = [5, -3, 100, 7, 7, 0, 42]
    prev = 0
    for t, x in enumerate(seq):
        out = c.tick(s=x)
        assert out["own"] == x + 1, t
        assert out["before"] == prev, t           # the writer, before writing: its own last value
        assert (out["r1"], out["r2"], out["r3"]) == (prev, prev, prev), t
        prev = x + 1


def test_replicated_writer_own_element(build):
    c = build("shared")
    seq = [1, 2, 3, -50, 9]
    last = None
    for t, x in enumerate(seq):
        out = c.tick(s=x)
        assert out["rown"] == [x, x + 10, x + 20], t
        if last is None:
            assert out["rother"] == [0, 0, 0]
        else:
            assert out["rother"] == [last + 10, last + 20, last], t
        last = x
