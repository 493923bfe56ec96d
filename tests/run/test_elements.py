"""Wiring one element of an array output (language.md section 10)."""


def test_output_elements_reach_their_own_inputs(build):
    c = build("elements")
    # B sends [x, x+1, x+2]; C[i] takes element 2-i and sends it times ten to a[i]
    assert c.tick(x=5)["a"] == [70, 60, 50]
    assert c.tick(x=-1)["a"] == [10, 0, -10]
