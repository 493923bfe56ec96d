"""controllers/walk.bl on flat ground over the paper's serial link (issue 12): the whole controller's
gait as the 1997 robot walked it, a reading 110..210 ms old when its command reaches the servos."""
import numpy as np

from sim_harness.loop import Episode, Scenario

from .common import needs_blc

pytestmark = needs_blc


def lights(walk, seconds, names, seed=0, params=None, **sc):
    """One run over the paper's link, noise 1: the named lights each tick, and the body's x."""
    c = walk.clone()
    ep = Episode(c, Scenario(sc.pop("terrain", "flat"), seed=seed, noise=1.0, link="paper", **sc))
    for k, v in (params or {}).items():     # after Episode: P_init resets parameters
        c.params()[k] = v
    rec = {k: [] for k in names}
    x = []
    for _ in range(int(round(seconds * 100))):
        ep.tick()
        for k in names:
            rec[k].append(np.array(c.actuator(k), dtype=bool))
        x.append(ep.sensors.truth(ep.d)["pos"][0])
    return {k: np.array(v) for k, v in rec.items()}, np.array(x)


def test_no_sound_leg_leaves_the_gait_ring_on_flat_ground(walk):
    # faults.bl's LegCheck took a leg whose swing never read below -hang_force out of the ring; over the
    # link the sound legs' lowest swing reading spans -31..-150 (gain and offset per channel), and at
    # frozen_lifts 2 seed 0's RR was out at 2.4 s, LR at 17 s: the robot limped on four legs (2.06 cm/s)
    rec, x = lights(walk, 4.0, ("leg_lost", "stepping"))
    assert not rec["leg_lost"].any(), np.nonzero(rec["leg_lost"].any(axis=0))[0]
    steps = (rec["stepping"][1:] & ~rec["stepping"][:-1]).sum(axis=0)
    assert steps.min() >= 1, steps


def test_the_slow_gait_s_rear_delay_is_three_step_times_not_the_time_since_the_last_step(walk):
    # 4.1: the slow gait delays the rear legs three times the time to perform a step. Gait took that time
    # at every return of the leg's ground state, and over the link a stance leg's force dips past
    # down_grace: it became the time since the leg's last step, and the rear legs waited for ever
    # (seed 0, 20 s: one or two steps a leg, 0.30 cm/s)
    rec, x = lights(walk, 20.0, ("stepping",), commands=(100, 0, 2))
    steps = (rec["stepping"][1:] & ~rec["stepping"][:-1]).sum(axis=0)
    assert steps.min() >= 3, steps
    assert (x[-1] - x[0]) * 100 / 20.0 > 0.8


def heading_change(walk, seconds, seed=0, **sc):
    """One run over the paper's link, noise 1: the heading's change, degrees."""
    from sim_harness import metrics
    c = walk.clone()
    ep = Episode(c, Scenario("flat", seed=seed, noise=1.0, link="paper", **sc))
    quat = []
    for _ in range(int(round(seconds * 100))):
        ep.tick()
        quat.append(ep.sensors.truth(ep.d)["quat"])
    yaw = np.degrees(np.unwrap(metrics.yaw_of(np.array(quat))))
    return float(yaw[-1] - yaw[0])


def test_turn_in_place_makes_the_paper_s_rate(walk):
    # 6.2: 360 degrees in place in about 20 s. The yaw balance weighs only the legs on the ground, and
    # aiming at level sides it ended each stance half way through the legs' travel: half the turn the
    # step lengths ask for (seed 1: 120 degrees in 10 s). Aimed at the mirror of where the steps put the
    # feet (SpeedDirection.yaw_target), the stance legs sweep the whole step
    yaw = heading_change(walk, 10.0, seed=1, commands=(0, 100, 0))
    assert abs(yaw) >= 180.0, yaw


def test_cliff_avoidance_stays_quiet_on_flat_ground(walk):
    # Land's deep bit (a leg come down from a step lower than it stood by edge_depth: an edge?) was read
    # against the leg's own lift before the step and at once: over the link a touchdown is heard some
    # 25 ticks late while Land runs on, and the height balance had lowered the others while the leg was
    # up, so a landing on flat ground read deep and cliff avoidance slowed the robot to caution_speed
    # (seeds 0-2, 20 s: the cliff bit set in every run, 60 / 36 / 49 cm walked; now 91 / 104 / 109)
    c = walk.clone()
    ep = Episode(c, Scenario("flat", seed=0, noise=1.0, link="paper"))
    bits = 0
    for _ in range(2000):
        ep.tick()
        bits |= int(c.actuator("body_reflexes"))
    assert not bits & 32, bits          # BODY_CLIFF


def test_the_slow_gait_s_rear_delay_survives_a_stop_of_a_tick(walk):
    # Gait counted a rear leg's delay (three step times) only while the robot was walking and began it
    # again at every stop: cliff avoidance's Wary stops it for a tick or a few at a front leg's brief
    # search, and on seed 1 LR held both tokens from 11 s on and never stepped again (0.63 cm/s).
    # The count begins again only when the tokens go, and pauses while the robot stands.
    rec, x = lights(walk, 20.0, ("stepping",), seed=1, commands=(100, 0, 2))
    starts = rec["stepping"][1:] & ~rec["stepping"][:-1]
    assert starts[1200:].any(axis=0).all(), starts[1200:].sum(axis=0)
