"""Run-time indices out of range, with `index` and with nested arrays (language.md section 6)."""


def test_index_past_a_short_array(build):
    c = build("index_bounds")
    out = c.tick()
    assert out["o"] == [10, 11, 0, 0]          # X[2], X[3]: their writes are ignored
    # T[index][index % 3]: X[0] -> T[0][0], X[1] -> T[1][1]; X[2], X[3] are past T's 2 rows
    assert out["deep"] == [1, 5, 0, 0]
