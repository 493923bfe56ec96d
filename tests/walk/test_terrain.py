"""controllers/walk.bl's terrain behaviours (issue 12): the paper's section 6 cases, each a short run."""
import numpy as np

from sim_harness import metrics
from sim_harness.loop import Scenario

from .common import needs_blc
from .test_walk import Run

pytestmark = needs_blc


def test_standing_over_a_hole_the_whiskers_neither_raise_nor_turn_the_body(walk):
    """5, 6.1: standing (no speed or turn commanded) with the left front foot over a 4 cm hole the
    whiskers touch the hole's far rim. Steps anticipation raised the front for a step to climb and the
    pitch balance took the posture from the legs finding support: the body sank from 8 to 5.5 cm and
    tipped 13 degrees, the foot on the hole's floor 90% of the last second. Standing, it does not act."""
    r = Run(walk, Scenario("hole", {"d": 0.04, "leg": 0, "size": 0.12}, commands=(0, 0, 0))).run(4.0)
    br = np.array(r["body_reflexes"])
    assert not (br & (8 | 16)).any()
    tilt = np.degrees(np.arccos(np.clip(metrics.up_z(r["quat"]), -1, 1)))
    assert tilt[-100:].max() < 8.0
    assert r["pos"][-1, 2] > 0.075                    # the body not sunk (it stands 7.9 cm up)
    assert r["feet"][-100:, 0].mean() > 0.9           # the foot on the hole's floor


def test_standing_against_a_wall_the_whiskers_do_not_turn_the_robot(walk):
    """5: wall avoidance "slightly decrements the step length of legs on the opposite side". Standing
    (no speed or turn commanded) the step length is 0: the turn it added walked the robot round in
    place, 28 degrees in 4 s with its whiskers on a wall at 20 degrees. Standing it takes no step."""
    r = Run(walk, Scenario("wall", {"dist": 0.0, "angle": 20.0}, commands=(0, 0, 0))).run(4.0)
    assert not (np.array(r["body_reflexes"]) & 16).any()
    assert not r["stepping"].any()
    assert abs(r.heading_deg()) < 8.0


def test_walking_up_a_slope_is_not_a_cliff(walk):
    """(an extension to 5's cliff avoidance) walking up a 20 degree slope over the paper's link the front
    legs search for support (slope adaptation holds the legs back, their load reads short of touchdown):
    cliff avoidance took that for a cliff and backed the robot down the slope, 19 cm in 20 s (seed 1).
    Nose up the ground rises ahead: a front leg searching there is not at a cliff."""
    sc = Scenario("slope", {"a": 20.0}, seed=1, noise=1.0, link="paper")
    r = Run(walk, sc).run(10.0)
    assert not (np.array(r["body_reflexes"]) & 32).any()
    assert r["pos"][-1, 0] - r["pos"][0, 0] > 0.05


def test_standing_the_feet_stay_on_the_floor(walk):
    """3.1's Land on a robot that stands still (no command) on flat ground over the paper's link. A stance
    leg that lost its load dipped continuously, 2 a tick and faster after 0.5 s: it heard its contact a
    link's latency late, some 50 counts (5 degrees) past the floor, took the whole weight, and the others
    unloaded and dipped in turn: the robot rocked from its middle legs to its corners, all six feet on
    the floor on 2% (seed 0) and 13% (seed 1) of the last 2 s. Standing, the dip goes in quanta, each
    waited on for the link's latency: 100% on both."""
    for seed in (0, 1):
        r = Run(walk, Scenario("flat", seed=seed, noise=1.0, link="paper", commands=(0, 0, 0))).run(5.0)
        feet = r["feet"][-200:]
        assert feet.all(axis=1).mean() >= 0.9, (seed, feet.mean(axis=0))


def test_standing_a_leg_over_a_hole_reads_its_own_weight_as_unloaded(walk):
    """3.1's Land needs the foot unloaded: a hanging leg holds up its own weight and its force sensor reads
    it negative (about -48 counts, with the channel's offset); by the magnitude of the reading it was
    loaded, and a foot over a hole (no command, the paper's link) came down only as far as the stance dips
    of a leg that read unloaded now and then took it: the hole's floor carried it on 70% (LF over 8 cm,
    seed 1) and 61% (RF over 4 cm, seed 3) of the last 2 s. Standing, a reading below -contact_off for
    contact_hang ticks is a hanging leg: 100% on both. Since Land backs off a continuous dip's overshoot
    and the beta gestures move every foot alike, those holes' floors are reached with or without the rule
    (LF, LR, RF, RR over 4 cm and LF, RF over 6 cm, seeds 0-3: the same floor fractions with
    contact_hang 101), so the rule is checked by itself: standing on flat ground with LF's reading held at
    -45 (a hanging leg's), LF is read unloaded after 0.87 s; without the rule (contact_hang 101) never."""
    from sim_harness.faults import Faults
    for params in ({}, {"contact_hang": 101}):
        sc = Scenario("flat", seed=0, noise=1.0, link="paper", commands=(0, 0, 0),
                      faults=Faults.parse("stuck-force=LF=-45"))
        g = Run(walk, sc, params=params).run(3.0)["on_ground"][:, 0]
        if params:
            assert g.all()                              # by the magnitude alone: loaded throughout
        else:
            assert not g[150:].any()                    # read unloaded within 1.5 s, and it stays so


def test_standing_a_leg_that_found_a_hole_s_floor_backs_off_its_overshoot():
    """3.1's Land, standing (no command) over the paper's link: a leg over a hole dips on down without
    waiting once past land_dip_depth, and hears its touchdown a link's latency (up to land_hear_ticks) late.
    What it went down in that time was below its foot: pressed there, it took most of the robot's weight
    and lifted the others (sim_harness.eval's hole measure, the other five feet loaded, with the gestures
    scaled to the feet's rise (next test): LR over 4 cm, seed 2, 7%; RM over 2 cm, seed 2, 11% of the last
    2 s). At touchdown it goes back up by what it went down in that latency: 100% on both. (Before the
    gestures were scaled: RF over 4 cm, seed 0, 32% -> 100%; RM over 2 cm, seed 2, 10% -> 100%.)"""
    from sim_harness import eval as ev
    for leg, d, seed in ((2, 0.04, 2), (4, 0.02, 2)):
        job = dict(id="hole", kind="hole", terrain="hole", leg=leg, x=(leg, d), tp=dict(d=d, leg=leg, size=0.12),
                   cmd=(0, 0, 0), T=6.0, set="tune", seed=seed)
        r = ev.hole(job)
        assert r["ok"] and r["support_fraction"] >= 0.9, (leg, d, seed, r)


def test_standing_the_beta_gestures_move_every_foot_alike():
    """3.2's beta balances correct along gestures that move every leg alike, and a leg's foot rises
    50 cos b + 100 sin b mm per radian of its beta b: 13 at -20 degrees, reaching down, 103 at 40. In counts
    alike, the gestures that lowered the body onto a leg reaching into a hole, or onto a leg set on a block,
    lifted the raised neighbours off the ground while they still read loaded (sim_harness.eval's strict
    measure, standing over the paper's link: RF on a 4 cm block, seed 0, all six feet loaded on 23% of the
    last 2 s; LR over a 4 cm hole, seed 0, the other five on 30%). Scaled to the same rise of every foot:
    100% on both."""
    from sim_harness import eval as ev
    r = ev.placed(dict(id="single_leg_obstacle", kind="placed", leg=3, x=(3, 0.04), tp=dict(h=0.04, leg=3), T=5.0,
                       set="tune", seed=0))
    assert r["ok"], r
    r = ev.hole(dict(id="hole", kind="hole", terrain="hole", leg=2, x=(2, 0.04), tp=dict(d=0.04, leg=2, size=0.12),
                     cmd=(0, 0, 0), T=6.0, set="tune", seed=0))
    assert r["ok"], r


def test_down_a_20_degree_slope_the_body_is_pitched_towards_level_and_does_not_fall(walk):
    """(an extension to 3.2.1's slope adaptation) the advance offset, clamped at 25 degrees of alpha, moves a
    foot 2 cm on the 5 cm hip link, where on a steep slope the centre of mass, 10 cm up, sits several cm
    downhill of the feet. Past 10 degrees the body is also pitched back towards level (the front raised going
    down). Over the paper's link seed 6 tipped over 20 degrees down without it; with it it walks down."""
    from sim_harness.loop import Episode
    tr = Episode(walk.clone(), Scenario("slope", {"a": -20.0}, seed=6, noise=1.0, link="paper")).run(20.0)
    tilt = np.degrees(np.arccos(np.clip(metrics.up_z(tr.quat), -1, 1)))
    assert tilt.max() < metrics.FALL_TILT_DEG
    assert tr.pos[-1, 0] - tr.pos[0, 0] > 0.30


def test_on_a_slope_the_whiskers_touch_no_step_s_face(walk):
    """5: on a slope the front IR beams tip with the body and run parallel to the ground (they see nothing)
    and the whiskers touch the ground rising ahead: taken for a step's face, up 30 degrees the climbing mode
    came on within 1 s and, the body nose up past climb_hold, lasted all run (and with it the levelling stood
    down). A step's face is met with the body near level. (Over the paper's link, through Episode.run.)"""
    from sim_harness.eval import Probe
    from sim_harness.loop import Episode
    c = Probe(walk.clone(), ("climbing",))
    Episode(c, Scenario("slope", {"a": 30.0}, seed=0, noise=1.0, link="paper")).run(4.0)
    assert len(c.light("climbing")) == 400 and not c.light("climbing").any()


def test_in_the_slow_gait_a_stance_leg_dips_in_quanta(walk):
    """4.3's slow gait in the whole controller over the paper's link: five or six legs stand at a time, and a
    stance leg's dip at 2 a tick, heard a link's latency late, went past the floor: the body climbed (10.2 cm
    up, 8 cm with the legs vertical) and rocked, 0.89 cm/s (seed 2, 20 s). Its dips go in quanta, as when
    standing: 1.83 cm/s (seeds 0-7: 1.40 -> 1.74, a third of the tripod's 4.31 is 1.44)."""
    r = Run(walk, Scenario("flat", seed=2, noise=1.0, link="paper", commands=(100, 0, 2))).run(20.0)
    assert (r["pos"][-1, 0] - r["pos"][0, 0]) * 100 > 27.0


def test_on_30_degree_slopes_the_robot_takes_the_slow_gait_and_does_not_fall(walk):
    """(an extension: section 7's self-adaptation, behavior that changes with the terrain) on a slope the
    centre of mass sits downhill of the feet and the uphill legs carry little load: over the paper's link
    the tripod fell on 15 of 16 runs at +-30 degrees (seeds 0-7), the slow gait (4.3) on 2, the slow gait
    with steps half as long on 1 of 32 (seeds 0-15). Past 25 degrees of ground slope SlopeGait takes the
    slow gait and halves the steps: down 30 degrees seed 0 fell in the tripod and in the slow gait with
    whole steps, up 30 seed 5 in the tripod; here they walk, a leg or so stepping at a time. On a 10 degree
    slope the tripod stays."""
    for a, seed in ((-30.0, 0), (30.0, 5)):
        r = Run(walk, Scenario("slope", {"a": a}, seed=seed, noise=1.0, link="paper")).run(20.0)
        tilt = np.degrees(np.arccos(np.clip(metrics.up_z(r["quat"]), -1, 1)))
        assert tilt.max() < metrics.FALL_TILT_DEG, (a, seed, tilt.max())
        assert r["stepping"][200:].sum(axis=1).mean() < 1.5, (a, seed)
    r = Run(walk, Scenario("slope", {"a": 10.0}, seed=0, noise=1.0, link="paper")).run(6.0)
    assert r["stepping"][200:].sum(axis=1).mean() > 2.0
