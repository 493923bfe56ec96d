"""`(x >> c) & 1` of an unsigned x is emitted as a test of bit c in the byte that holds it (emit_c.py,
bit_test: avr-gcc -Os shifts a 32-bit value a bit at a time in a loop), with the language's
value: bit c of x, 0 for a count at or past the width (section 5.2). Every width, by a sensor's
count of 0..70 (the interpreter follows every tick), by a parameter set to 0..70, and by
literals; the C tests the bit in its byte."""
import random

from blc.driver import compile_ir
from blc.emit_c import emit

from .conftest import PROGRAMS, WithInterpreter

WIDTHS = (8, 16, 32, 64)


def bit(x, c, w):
    return 0 if c >= w else (x >> c) & 1


def test_bit_test_values(build):
    c = WithInterpreter(build("bit_test"), str(PROGRAMS / "bit_test.bl"))
    rnd = random.Random(5)
    lit = {8: (7, 8), 16: (15, 3), 32: (31, 32), 64: (63, 40)}
    for k in (0, 1, 7, 8, 15, 16, 18, 31, 32, 33, 63, 64, 70, 255):
        c.set_param("k", k)
        for n in list(range(0, 71)) + [200, 255]:
            xs = {w: rnd.choice([0, (1 << w) - 1, 1 << rnd.randrange(w), rnd.getrandbits(w)]) for w in WIDTHS}
            out = c.tick(n=n, **{f"x{w}": xs[w] for w in WIDTHS})
            for w in WIDTHS:
                x = xs[w]
                want = [bit(x, n, w), bit(x, k, w), bit(x, lit[w][0], w), bit(x, lit[w][1], w)]
                assert out[f"r{w}"] == want, (w, x, n, k)


def test_bit_test_is_a_mask():
    prog, rep = compile_ir(str(PROGRAMS / "bit_test.bl"))
    assert prog is not None, rep.render()
    code, _h = emit(prog, "bit_test.h", "bit_test.bl")
    assert "(uint8_t)(in->x32 >> (prm->k & 24u))" in code and "(uint8_t)(in->x64 >> (in->n & 56u))" in code
    # a literal count at or past the width keeps the shift (its value is 0): x8 >> 8, x32 >> 32
    assert code.count("bl_shr_") == 2 and "bl_shr_u16" not in code and "bl_shr_u64" not in code
