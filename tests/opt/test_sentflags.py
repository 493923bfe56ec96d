"""blc/opt/sentflags.py: the sent flags some code tests; the others are never written."""
from blc.opt import build_plan


def test_sent_flags_tested(compiled):
    # tests/run/programs/direct.bl: SA.b is sent every tick in no module, so RM.b, RN.b and R0.b
    # take it as sent and RM.bd's delayed wire reads `ticked`; SM.p has no reader. SA.a (sent
    # sometimes), SS.o (a suppressor on it) and SM.o (RM.o reads it) keep theirs
    prog = compiled("direct.bl")
    plan = build_plan(prog)
    assert ("SA", "b") not in plan.sent_tested and ("SM", "p") not in plan.sent_tested
    assert {("SA", "a"), ("SS", "o"), ("SM", "o")} <= plan.sent_tested
    # the plain form writes every flag, whatever this set says
    assert "(all written)" in build_plan(prog, optimise=False).dump()


def test_module_sent_flag_is_mod_active(compiled):
    # tests/run/programs/module_sent.bl: S, in module M, sends o, p and q in every tick it runs;
    # R (no module) takes o in the same tick and step 3 takes q, whose flag is then M's
    # mod_active; p's delayed wire is read in the next tick, after M may have changed, so it
    # keeps its flag (copied at the tick's end)
    from blc.emit_c import emit
    prog = compiled("module_sent.bl")
    plan = build_plan(prog)
    assert ("S", "o") not in plan.sent_tested and ("S", "q") not in plan.sent_tested
    assert ("S", "p") in plan.sent_tested
    code, _h = emit(prog, "module_sent.h", "module_sent.bl")
    assert "s_o;" not in code and "s_q;" not in code and "s->b_S.ds_p = s->b_S.s_p" in code
    assert "(s->mod_active[0] != 0) ? s->b_S.o_o" in code and "if (s->mod_active[0]) { /* S.q" in code
