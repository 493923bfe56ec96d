"""Sections 10, 13, 14: same-tick and delayed wires, loops, the schedule, sensors on wires."""
import pytest


@pytest.fixture(scope="module")
def w(build):
    return lambda: build("wires")


def test_same_tick_chain_declared_backwards(w):
    c = w()
    seq = [5, 9, -4, 100, 0]
    assert [c.tick(s=v)["same3"] for v in seq] == [v + 3 for v in seq]


def test_delayed_one_tick_and_two_hops(w):
    c = w()
    seq = [5, 9, -4, 100, 0, 7]
    out = [c.tick(s=v) for v in seq]
    assert [o["del1"] for o in out] == [-5] + [v + 1 for v in seq[:-1]]
    assert [o["fr1"] for o in out] == [False] + [True] * 5
    # E.x gets D's message of the tick before; D sent -5 (its initial value) at tick 0
    assert [o["del2"] for o in out] == [-6, -5] + [v + 1 for v in seq[:-2]]


def test_loop_broken_by_a_delayed_wire(w):
    c = w()
    assert [c.tick(s=0)["loop"] for _ in range(8)] == [2 ** (t + 1) - 1 for t in range(8)]


def test_sensor_sends_every_tick_even_unchanged(w):
    c = w()
    assert [c.tick(s=3)["cnt"] for _ in range(10)] == list(range(1, 11))


def test_sensor_element_and_whole_array(w):
    c = w()
    out = c.tick(arr=[1, 2, 3])
    assert (out["elem"], out["whole"]) == (2, [1, 2, 3])
    out = c.tick(arr=[-7, 8, 32767])
    assert (out["elem"], out["whole"]) == (8, [-7, 8, 32767])


def test_sensor_latched_each_tick(w):
    c = w()
    # the value read in tick t is the one given for tick t, not a previous one
    for v in [1, 2, 3, -1, 99]:
        out = c.tick(s=v, arr=[v, v + 1, v + 2])
        assert (out["same3"], out["elem"], out["early"]) == (v + 3, v + 1, v)


def test_same_tick_controller_declared_after_its_target(w):
    c = w()
    seq = [1, 101, 5, 200, 200, 3]
    assert [c.tick(s=v)["early"] for v in seq] == [1, 202, 5, 400, 400, 3]
