"""controllers/walk.bl's Step and Skip reflex (3.1) as the obstacle fields of 6.3 exercise them."""
import mujoco
import numpy as np

from sim_harness.loop import Episode, Scenario
from sim_harness.sensors import ANALOG_SLICES

from .common import needs_blc

pytestmark = needs_blc

LEG = 4  # Fig. 5: the first leg to step


def test_skip_after_the_swing_retracts_the_leg_the_way_it_came(walk):
    """3.1: Skip retracts a leg that collides while moving forward and re-issues the movement higher.
    A foot stopped against a face as its swing ends (the command at its target, the foot high above
    where it stood) is still watched; its retraction was taken on the side of `target > a_pos`, false
    with the command at the target, and the leg was moved on into the obstacle by skip_back (12 of the
    33 Skips of the 5 cm field, seeds 0-3). Flat ground, no link: a push read on leg 4's advance motor
    just as its first swing reaches its target (what a block's face there gives) must move it back."""
    c = walk.clone()
    ep = Episode(c, Scenario("flat", seed=0, noise=0.0))
    fa = ANALOG_SLICES["force_alpha"].start + LEG
    alpha, skip, push_at = [], [], None
    for k in range(300):
        r = ep.sensors.read_vec(ep.d)
        # the swing done: the command still for two ticks, ahead of where the leg stood
        if push_at is None and len(alpha) > 3 and alpha[-1] == alpha[-2] == alpha[-3] and alpha[-1] > 200:
            push_at = k
        if push_at is not None and k < push_at + 10:
            r[0][fa] = 700
        a, b = c.tick_vec(*r)
        ep.servo(a, b)
        mujoco.mj_step(ep.m, ep.d, nstep=ep.nstep)
        alpha.append(int(a[LEG]))
        skip.append(bool(c.actuator("skip_fired")[LEG]))
    assert push_at is not None
    target = alpha[push_at - 1]
    after = np.array(alpha[push_at:push_at + 40])
    assert any(skip[push_at:push_at + 20])                 # Skip heard the push
    assert after.max() <= target, (target, after.max())    # never further on into the obstacle
    assert after.min() < target - 60, (target, after.min())  # but back, away from it


def test_the_climbing_mode_ends_on_level_ground(walk):
    """5 (an extension): steps anticipation's climbing mode lasts while the body is nose up past
    climb_hold, its rear legs still below a step; but the raise it keeps lifts the nose about 7 degrees
    on level ground by itself (the front legs 30 degrees more extended than the rear ones). Counted in
    the nose-up, the raise held the mode for good once begun: on flat ground (seed 3, where a whisker's
    glitch and a front leg's landing began it at 2.5 s) the front stayed raised to the end of the run,
    87% of it (seeds 6, 7: 74, 69%). Less the raise's own pitch, it ends (at 15.7 s)."""
    from sim_harness.eval import Probe
    c = Probe(walk.clone(), ("climbing",))
    Episode(c, Scenario("flat", seed=3, noise=1.0, link="paper")).run(20.0)
    climbing = c.light("climbing").astype(bool)
    assert climbing.any()                   # the case is met: the mode begun on flat ground ...
    assert not climbing[-200:].any()        # ... and over by the last 2 s
