"""A delayed wire from a sensor (language.md section 10): the reading of the tick before."""


def test_delayed_sensor_wire_lags_one_tick(build):
    c = build("delayed_sensor")
    outs = [c.tick(x=v) for v in (5, 6, 7, 8)]
    assert [o["now"] for o in outs] == [5, 6, 7, 8]
    # tick 0 has no previous reading: no message, the actuator keeps its initial -1
    assert [o["late"] for o in outs] == [-1, 5, 6, 7]
    assert [o["late_fresh"] for o in outs] == [False, True, True, True]
