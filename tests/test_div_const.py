"""Division by a constant (bl_divk_*, bl_modk_*): the quotient and remainder of bl_div_* and
bl_mod_* for every 8- and 16-bit dividend and a spread of 32-bit ones, with the m and p the
emitter computes; and the emitter writes them only for divisors other than 0, 1 and -1."""
import os
import shutil
import subprocess

import pytest

from blc.emit_c import div_magic
from blc.types import IntT

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DIVISORS = sorted(set(range(-70, 71)) | {100, 127, -127, 128, 255, 1000, 4095, 4096, 32767,
                                         -32767, 65535, 100000, 65536, 7 * 65536 + 3, 2147483647})


def magic(t: IntT, ad: int):
    if ad & (ad - 1) == 0:
        return 0, ad.bit_length() - 1
    if t.bits == 32:
        mp = div_magic(ad, (1 << 32) - 1, 32)
        return mp if mp and mp[1] >= 32 else (0, 0)
    return div_magic(ad, t.hi if not t.signed else 1 << (t.bits - 1), t.bits)


def program() -> str:
    L = ['#include <stdio.h>', '#include "bl_runtime.h"', 'int main(void) {', '    long bad = 0, i;']
    for bits in (8, 16, 32):
        for signed in (True, False):
            t = IntT(bits, signed)
            T = ("int" if signed else "uint") + f"{bits}_t"
            for d in DIVISORS:
                if d in (-1, 0, 1) or (not signed and d < 0) or abs(d) > t.hi:
                    continue
                mp = magic(t, abs(d))
                if mp is None:   # the emitter writes bl_div_N for these
                    continue
                m, p = mp
                suf = "u" if bits < 32 else "ul"
                q = f"bl_divk_{t.name}(a, {abs(d)}{suf}, {m}u, {p})"
                if d < 0:
                    q = f"bl_neg_{t.name}({q})"
                r = f"bl_modk_{t.name}(a, {abs(d)}{suf}, {m}u, {p})"
                dv = f"({T})({d}L)"
                if bits < 32:
                    loop, val = f"for (i = {t.lo}; i <= {t.hi}; i++)", f"({T})i"
                else:
                    loop = "for (i = 0; i < 40000; i++)"
                    val = f"({T})(i < 20000 ? (i * 107375L - 2147483647L - (i & 1)) : (i - 30000) * 7)"
                L.append(f'    {loop} {{ {T} a = {val}; if ({q} != bl_div_{t.name}(a, {dv}) || '
                         f'{r} != bl_mod_{t.name}(a, {dv})) {{ if (bad++ < 10) printf("{t.name} %ld / {d}\\n", (long)a); }} }}')
    L += ['    printf("bad %ld\\n", bad);', '    return bad != 0;', '}']
    return "\n".join(L) + "\n"


def test_magic_numbers():
    # the textbook ones: 6 and 10 for 32 bits, 6 for 16, and none that fits for 7 in 16 bits
    assert div_magic(6, (1 << 32) - 1, 32) == (2863311531, 34)
    assert div_magic(10, (1 << 32) - 1, 32) == (3435973837, 35)
    assert div_magic(6, 32768, 16) == (43691, 18)
    assert div_magic(7, 65535, 16) is None
    for d in (3, 5, 6, 7, 9, 10, 100, 255):
        for nmax, mbits in ((255, 8), (128, 8), (65535, 16), (32768, 16)):
            mp = div_magic(d, nmax, mbits)
            if mp:
                m, p = mp
                assert m < 1 << mbits
                assert all((n * m) >> p == n // d for n in range(nmax + 1))


@pytest.mark.skipif(not shutil.which("cc"), reason="no C compiler")
def test_divk_equals_div(tmp_path):
    src = tmp_path / "divk.c"
    src.write_text(program())
    exe = tmp_path / "divk"
    subprocess.run(["cc", "-O1", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-I", os.path.join(ROOT, "runtime_c", "include"), str(src), "-o", str(exe)],
                   check=True)
    p = subprocess.run([str(exe)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout


CASES = {"i8": [2, 3, -3, 6, 7, 64, -128, 127], "u8": [2, 3, 7, 10, 128, 255],
         "i16": [2, 4, -4, 6, 7, 100, -1000, 32767], "u16": [3, 7, 16, 1000, 65535],
         "i32": [2, 6, -10, 100, 65536, 1000003], "u32": [3, 8, 100, 4000000000],
         "i64": [6, -100], "u64": [10]}


def tdiv(a, b):
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def test_constant_divisions_run_as_specified(tmp_path):
    from blc.binding import load
    lines = []
    for t, ds in CASES.items():
        n = len(ds)
        lines += [f"sensor x_{t}: {t};", f"actuator q_{t}: [{t}; {n}];", f"actuator r_{t}: [{t}; {n}];"]
    lines.append("behavior D {")
    for t, ds in CASES.items():
        lines += [f"  in x_{t}: {t};", f"  out q_{t}: [{t}; {len(ds)}];", f"  out r_{t}: [{t}; {len(ds)}];"]
    lines.append("  always {")
    for t, ds in CASES.items():
        lines.append(f"    send q_{t}([{', '.join(f'x_{t} / {d}' for d in ds)}]);")
        lines.append(f"    send r_{t}([{', '.join(f'x_{t} % {d}' for d in ds)}]);")
    lines += ["  }", "}"]
    for t in CASES:
        lines += [f"wire x_{t} -> D.x_{t};", f"wire D.q_{t} -> q_{t};", f"wire D.r_{t} -> r_{t};"]
    src = tmp_path / "divs.bl"
    src.write_text("\n".join(lines) + "\n")
    c = load(str(src), str(tmp_path))
    import random
    rnd = random.Random(5)
    for _ in range(300):
        xs = {}
        for t in CASES:
            w = int(t[1:])
            lo, hi = (-(1 << (w - 1)), (1 << (w - 1)) - 1) if t[0] == "i" else (0, (1 << w) - 1)
            xs[f"x_{t}"] = rnd.choice([lo, hi, 0, -1 if lo else 1, rnd.randint(lo, hi),
                                       rnd.randint(max(lo, -300), min(hi, 300))])
        out = c.tick(**xs)
        for t, ds in CASES.items():
            a = xs[f"x_{t}"]
            assert list(out[f"q_{t}"]) == [tdiv(a, d) for d in ds], (t, a)
            assert list(out[f"r_{t}"]) == [a - tdiv(a, d) * d for d in ds], (t, a)
    text = (tmp_path / "divs.c").read_text()
    assert "bl_divk_i16(" in text and "bl_modk_u32(" in text
    # u16 / 7: no 16-bit multiplier fits (the input latched, or read where the sensors are)
    assert "bl_div_u16(x" in text.replace("self->i_", "").replace("in->", "")
