"""Section 7: actuators' initial values (held until a message) and the safe posture."""

INIT = dict(a=12, b=40, c=0, arr=[1, 2, 3], pose={"alpha": 5, "beta": -5}, m=1, q=320, flag=True)
SAFE = dict(a=-3, b=40, c=0, arr=[0, 0, 0], pose={"alpha": 0, "beta": 900}, m=2, q=-128,
            flag=True)
SENT = dict(a=100, b=101, c=102, arr=[7, 8, 9], pose={"alpha": 1, "beta": 2}, m=0, q=512,
            flag=False)


def test_initial_values_until_a_message(build):
    c = build("safe")
    assert c.tick(go=False) == INIT
    assert c.tick(go=False) == INIT
    assert c.tick(go=True) == SENT
    assert c.tick(go=False) == SENT          # held


def test_safe_posture(build):
    c = build("safe")
    assert c.safe() == SAFE
    c.tick(go=True)
    assert c.safe() == SAFE                  # does not depend on the state
