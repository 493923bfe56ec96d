"""Section 8.3 (replicated behaviors, NEXT-table wiring) and section 6 (parameters)."""
import random

RING = [0, 1, 2, 5, 4, 3]        # the holders in turn: 0 -> NEXT[0]=1 -> 2 -> 5 -> 4 -> 3 -> 0


def w16(x):
    return (x + 2**15) % 2**16 - 2**15


def test_token_ring_through_next(build):
    c = build("replicated")
    seen = [0] * 6
    hops = [0] * 6
    for t in range(300):
        out = c.tick(load=[0] * 6)
        h = RING[t % 6]
        if t > 0:
            seen[h] += 1
        hops[h] = t % 256            # u8 hop count wraps
        assert out["has"] == [i == h for i in range(6)], t
        assert out["hops"] == hops, t
        assert out["seen"] == seen, t
        assert out["idx"] == list(range(6))


def test_index_and_per_instance_sensor(build):
    c = build("replicated")
    rnd = random.Random(3)
    for _ in range(50):
        load = [rnd.randrange(-32768, 32768) for _ in range(6)]
        assert c.tick(load=load)["val"] == [w16(load[i] * (i + 1) - i) for i in range(6)]


def test_parameters_defaults_and_changes(build):
    c = build("params")
    assert c.get_param("gain") == 3
    out = c.tick(x=7, k=2)
    assert (out["y"], out["t"], out["pd"], out["md"], out["h"], out["b"], out["f"]) == \
        (21, 30, 13, 1, 64, 2**64 - 1, 24)
    c.set_param("gain", -2)
    c.set_param("table", [1, 2, 3, 4])
    c.set_param("g", {"kp": 5, "kd": 100})
    c.set_param("mode", 2)
    c.set_param("half", 3 * 256)          # 3.0 in q8_8: 9.0 squared
    c.set_param("big", 12345)
    out = c.tick(x=7, k=3)
    assert (out["y"], out["t"], out["pd"], out["md"], out["h"], out["b"], out["f"]) == \
        (-14, 4, 135, 2, 9 * 256, 12345, -16)
    c.set_param("enabled", False)
    assert c.tick(x=7, k=0)["y"] == -1
    assert c.tick(x=7, k=9)["t"] == 0          # run-time index past the end reads zero
    c.set_param("enabled", True)
    assert c.tick(x=7, k=0)["y"] == -14
    c.init()                                   # P_init: defaults again
    assert c.get_param("gain") == 3 and c.tick(x=1, k=0)["y"] == 3
