"""Inputs read where their source keeps the message, and sent flags that are not tested where a
message surely comes (opt/direct.py, opt/sends.py): the same actuators and the same trace
events, field by field, as the reference build that latches every input (emit(plain=True)), with
module switching, reset modules, suppression, delayed wires, handlers, elements and rings."""
import ctypes
import random

import pytest

from blc.binding import TRACE_FN, Controller
from build_cache import compiled

from .conftest import PROGRAMS, ROOT
from .test_compilers import random_sensors


def run(path, plain, seed, n, cflags=("-DBL_TRACE",), params=None):
    lib, man, c_path = compiled(path, cflags=cflags, plain=plain)   # one build a run
    c = Controller(lib, man)
    events = []
    if "-DBL_TRACE" in cflags:
        def on_event(_user, ev):
            e = ev.contents
            events.append((e.tick, e.kind, e.what, e.who, e.value))
        c._cb = TRACE_FN(on_event)
        fn = getattr(c.lib, man["c"]["set_trace"])
        fn.argtypes = [ctypes.c_void_p, TRACE_FN, ctypes.c_void_p]
        fn(ctypes.addressof(c._state), c._cb, None)
    rnd = random.Random(seed)
    outs = []
    for t in range(n):
        if params and t % 40 == 0:
            for name, values in params.items():
                c.set_param(name, rnd.choice(values))
        outs.append(c.tick(**random_sensors(c, rnd)))
    return outs, events, open(c_path).read()


def same(path, seed=11, n=400, params=None):
    ref = run(path, True, seed, n, params=params)
    got = run(path, False, seed, n, params=params)
    for t, (x, y) in enumerate(zip(ref[0], got[0])):
        assert x == y, (t, x, y)
    assert len(ref[1]) == len(got[1])
    for x, y in zip(ref[1], got[1]):
        assert x == y, (x, y)
    for flags in ((), ("-DBL_UNROLL=1",)):
        assert run(path, False, seed, n, cflags=flags, params=params)[0] == ref[0]
    return ref[2], got[2]


def test_direct_program_ticks_as_the_reference():
    same(PROGRAMS / "direct.bl", n=1500)


def test_what_is_read_in_place():
    from blc.driver import compile_ir
    from blc.emit_c import Emitter
    prog, rep = compile_ir(str(PROGRAMS / "direct.bl"))
    assert prog is not None, rep.render()
    e = Emitter(prog, "direct.bl")
    got = {f"{b}.{p}" for b, p in e.direct_inputs()}
    assert got == {
        "Ctl.c", "SA.k", "SS.k", "SM.k", "SN.k",  # sensors
        "RM.b", "RM.bd",       # switched reader, a source that sends every tick in no module
        "RM.o", "MR.x",        # the reader's own module
        "RM.kk", "R0.kk",
        "RN.o",                # the reader's own reset module
        "R0.a",                # SA.a starts at R0.a's 5: R0.ad (-2) and RR.a (0) keep a copy
        "R0.mo", "R0.np",      # a source switched, a reset source that sends every tick
        "R0.v1", "RR.e",       # elements
        "RR.ring",             # a ring, from a table
    }
    # kept: RM.a (SA runs while RM is off), RM.od and RN.pd (a delayed message lost when the
    # module stops), RM.np and RN.mo (another module), RN.b and R0.b (SA.b starts at RM.b's 4),
    # R0.mod (init), R0.no and R0.nod (reset), R0.so (suppressed output)
    assert Emitter(prog, "direct.bl", plain=True).direct_inputs() == {}
    # SA sends b in every tick and runs in every tick: a delayed wire from it carries a message
    # in every tick but the first, whatever its flags say
    from blc.emit_c import emit
    c, _h = emit(prog, "direct.h", "direct.bl")
    assert "s->ticked" in c and "s->ticked" not in emit(prog, "direct.h", "direct.bl", plain=True)[0]


def c_function(c: str, name: str) -> str:
    """The text of one function of generated C, from its name to its closing brace."""
    at = c.index(f" {name}(")
    return c[at:c.index("\n}\n", at)]


def test_untested_sent_flags_are_not_written():
    # an output whose every reader takes its message as surely sent has its flag neither cleared
    # nor set: SA.b (sent every tick, no module: RM.b, RN.b, R0.b read it as sent, RM.bd by
    # `ticked`) and SM.p (no reader); SA.a (sometimes sent) and SS.o (a suppressor on it) keep
    # theirs; so does every output of the plain form
    from blc.driver import compile_ir
    from blc.emit_c import emit
    prog, rep = compile_ir(str(PROGRAMS / "direct.bl"))
    assert prog is not None, rep.render()
    c, _h = emit(prog, "direct.h", "direct.bl")
    plain, _h = emit(prog, "direct.h", "direct.bl", plain=True)
    sa, sm, ss = (c_function(c, f"direct_b_{b}_run") for b in ("SA", "SM", "SS"))
    assert "self->s_b" not in sa and "self->s_p" not in sm
    assert "self->s_a = 0;" in sa and "self->s_a = 1;" in sa and "self->s_o = 1;" in ss
    assert "self->s_o = 1;" in sm   # RM.o reads SM.o's flag
    for b, port in (("SA", "b"), ("SM", "p")):
        body = c_function(plain, f"direct_b_{b}_run")
        assert f"self->s_{port} = 0;" in body and f"self->s_{port} = 1;" in body
    assert "\x00" not in c


def test_actuators_sent_every_tick_go_straight_to_out():
    # a, e[0], w (whole), s and c (sensors) get a message every tick: written to *out in step 3;
    # e[1] (sometimes), e[2] (no wire), m (a switched source), sup (a node), two (two wires) and
    # none are held in the state and copied out in step 7; the plain form copies the whole struct
    from blc.driver import compile_ir
    from blc.emit_c import emit
    prog, rep = compile_ir(str(PROGRAMS / "actuators.bl"))
    assert prog is not None, rep.render()
    c, _h = emit(prog, "actuators.h", "actuators.bl")
    step3 = c_function(c, "actuators_step3_actuators")
    for x in ("out->a = ", "out->e.v[0] = ", "out->w = ", "out->s = ", "out->c = ",
              "s->out.e.v[1] = ", "s->out.m = ", "s->out.two = "):
        assert x in step3, x
    tick = c_function(c, "actuators_tick")
    assert "*out = s->out;" not in tick
    copies = [ln.strip() for ln in tick.splitlines() if ln.strip().startswith("out->")]
    assert copies == ["out->e.v[1] = s->out.e.v[1];", "out->e.v[2] = s->out.e.v[2];",
                      "out->m = s->out.m;", "out->sup = s->out.sup;", "out->two = s->out.two;",
                      "out->none = s->out.none;"]
    plain, _h = emit(prog, "actuators.h", "actuators.bl", plain=True)
    assert "*out = s->out;" in c_function(plain, "actuators_tick") and "out->" not in \
        c_function(plain, "actuators_tick").replace("*out = s->out;", "")


def test_small_functions_are_inlined():
    # no loop and at most opt.functions.INLINE_NODES IR nodes: BL_INLINE; a loop (sum_squares,
    # first_neg) or a long body (compound) leaves it to the C compiler; the plain form never
    # inlines (test_programs_tick_as_the_reference[functions] runs both)
    from blc.driver import compile_ir
    from blc.emit_c import emit
    prog, rep = compile_ir(str(PROGRAMS / "functions.bl"))
    assert prog is not None, rep.render()
    c, _h = emit(prog, "functions.h", "functions.bl")
    plain, _h = emit(prog, "functions.h", "functions.bl", plain=True)
    for f in ("square", "clamp_step", "add1", "twice", "poke", "mirror", "nothing"):
        assert f"BL_INLINE " in c.split(f" functions_fn_{f}(const")[0].splitlines()[-1], f
    for f in ("sum_squares", "first_neg", "compound"):
        assert c.split(f" functions_fn_{f}(const")[0].splitlines()[-1].startswith("static "), f
    assert "BL_INLINE" not in plain


def test_inputs_every_instance_gets_alike_are_delivered_once():
    # R.p (two priorities), R.q (a resolve) and S.q (a machine's transition) come from the same
    # wires into every instance, from a source that runs before them all: the first instance
    # takes the message, the others read its copy; kept per instance: R.n (a suppressor on
    # R[1]'s), R.r (a ring), R.d (X, its delayed source, runs between R[1] and R[2]); R.e reads
    # the sensor in place; none in the plain form
    from blc.driver import compile_ir
    from blc.emit_c import Emitter, emit
    prog, rep = compile_ir(str(PROGRAMS / "shared_in.bl"))
    assert prog is not None, rep.render()
    e = Emitter(prog, "shared_in.bl")
    e.direct_inputs()
    assert e.shared_inputs() == {("R", "p"): 0, ("R", "q"): 0, ("S", "q"): 0}
    assert Emitter(prog, "shared_in.bl", plain=True).shared_inputs() == {}
    c, _h = emit(prog, "shared_in.h", "shared_in.bl")
    run = c_function(c, "shared_in_b_R_run")
    assert "s->g3[0].R.i_p" in run and "s->g3[0].R.f_q" in run and "self->i_n" in run
    assert "s->g3[0].S.f_q" in c_function(c, "shared_in_b_S_run")


@pytest.mark.parametrize("prog", sorted(p.stem for p in PROGRAMS.glob("*.bl")))
def test_programs_tick_as_the_reference(prog):
    same(PROGRAMS / f"{prog}.bl", n=300)


@pytest.mark.parametrize("prog", ["walk", "tripod", "stand"])
def test_controllers_tick_as_the_reference(prog):
    params = {"mg_only": [False, False, True]} if prog == "walk" else None
    same(ROOT / "controllers" / f"{prog}.bl", n=600, params=params)
