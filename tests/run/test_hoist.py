"""opt/hoist.py: the lets of a replicated behavior whose value is the same in every instance
(parameters, constants, inputs every instance gets alike) are computed by the first instance and
read by the others, with the same values (programs/hoist.bl; the interpreter follows every
tick, through a parameter's change and the module switched off and on); the lets of the
instance's own index or variables are not."""
from blc.driver import compile_ir
from blc.emit_c import emit
from blc.opt import build_plan

from .conftest import PROGRAMS, WithInterpreter


def test_hoisted_lets_are_the_first_instances():
    prog, rep = compile_ir(str(PROGRAMS / "hoist.bl"))
    assert prog is not None, rep.render()
    plan = build_plan(prog)
    first, lets = plan.hoisted["R"]
    assert first == 0 and [x.name for x in lets] == ["t", "u"]
    code, _h = emit(prog, "hoist.h", "hoist.bl")
    assert "int32_t l_t = s->h_R_0;" in code and "int16_t l_u = s->h_R_1;" in code
    assert "if (index == 0u) {" in code
    assert not build_plan(prog, optimise=False).hoisted


def test_hoisted_lets_values(build):
    c = WithInterpreter(build("hoist"), str(PROGRAMS / "hoist.bl"))
    sw = {5: 2, 8: 1, 20: 2, 23: 1}
    for t in range(40):
        if t == 12:
            c.set_param("g", -11)
        if t == 30:
            c.set_param("g", 32767)
        out = c.tick(k=(t * 37) % 200 - 100, sw=sw.get(t, 0))
        assert len(set(out["o"])) > 1 or t in range(6, 9) or t in range(21, 24), (t, out["o"])
