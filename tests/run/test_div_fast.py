"""bl_runtime.h's two faster divisions (a divisor the C compiler knows, the i16 divisor of 1 to
16 of BL_SMALL_DIV) give what C's division gives, with the language's corners (a / 0 == 0,
a % 0 == a, the most negative a / -1 wraps): every i16 dividend by every divisor of -20..20 at
run time, every i32 dividend of a range (and its edges) by divisors in and past i16 at run
time (BL_SMALL_DIV's i16 path for operands that fit), and by constants (3, 7, 100, 800, 32767, 2, 1024, -3; i32: 3, 7, 800, 100000,
2^31 - 1, 65536, -7 and edge dividends; i8 by 7 and 127), with each compiler at -O0, -Os and
-O2, with BL_SMALL_DIV 0 and 1. A wrong magic number in either table fails it (checked: m of
BL_KM_ less one, and the table's 43691 for d = 3 as 43690), and so does BL_SMALL_DIV's high half of
a 32-bit product from 16-bit ones (bl_umulhi_32) without its middle carry (checked); an i32
division by a run-time divisor narrowed to i16 with 32768 taken for an i16 fails it (checked)."""
import os
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]

CHECK = r"""
#include <stdio.h>
#include "bl_runtime.h"

#define K16(D) do { int16_t r_ = bl_div_i16(a, D), m_ = bl_mod_i16(a, D); \
  int32_t er = (int32_t)a / (D), em = (int32_t)a % (D); if ((D) == -1) { er = -(int32_t)a; em = 0; } \
  if (er > 32767) { er -= 65536; } if (r_ != er || m_ != em) { printf("k16 %d / %d: %d %d\n", a, D, r_, m_); bad++; } } while (0)
#define K32(D) do { int32_t x = (int32_t)a * 65537 + b; int32_t r_ = bl_div_i32(x, D), m_ = bl_mod_i32(x, D); \
  int64_t er = (int64_t)x / (D), em = (int64_t)x % (D); \
  if (r_ != er || m_ != em) { printf("k32 %ld / %ld\n", (long)x, (long)(D)); bad++; } } while (0)
int main(void) {
    long bad = 0;
    volatile int16_t vd;
    for (int32_t ai = -32768; ai <= 32767; ai++) {
        int16_t a = (int16_t)ai;
        for (int d = -20; d <= 20; d++) {
            vd = (int16_t)d;
            int16_t r = bl_div_i16(a, vd), m = bl_mod_i16(a, vd);
            int32_t er = d == 0 ? a : (d == -1 ? -(int32_t)a : (int32_t)a / d);
            int32_t em = d == 0 ? a : (d == -1 ? 0 : (int32_t)a % d);
            if (d == 0) er = 0;
            if (er > 32767) er -= 65536;
            if (r != er || m != em) { if (bad < 10) printf("%d / %d: %d %d (want %ld %ld)\n", a, d, r, m, (long)er, (long)em); bad++; }
        }
        K16(3); K16(7); K16(100); K16(800); K16(32767); K16(2); K16(1024); K16(-3);
        int16_t b = (int16_t)(ai * 31);
        K32(3); K32(7); K32(800); K32(100000); K32(2147483647); K32(65536); K32(-7);
        { int8_t c = (int8_t)a; int8_t r8 = bl_div_i8(c, 7), m8 = bl_mod_i8(c, 7); if (r8 != c / 7 || m8 != c % 7) bad++; }
        { int8_t c = (int8_t)a; int8_t r8 = bl_div_i8(c, 127), m8 = bl_mod_i8(c, 127); if (r8 != c / 127 || m8 != c % 127) bad++; }
    }
    {   /* i32 by a divisor known at run time: dividends and divisors in i16 (the narrow path) and
           either side past it */
        static const int32_t ds[] = {1, 2, 3, 7, 8, 13, 16, 17, 40, 250, 255, 256, 1000, 32767, 32768,
                                     -32768, -32769, -2, -3, -16, -17, -250, 65536, 100000,
                                     INT32_MAX, INT32_MIN, 0, -1};
        volatile int32_t vx, vy;
        for (int32_t i = -40000; i <= 40000; i += 7) {
            int32_t xs[3] = {i, (int32_t)((uint32_t)i * 60001u), i == 0 ? INT32_MIN : (i > 0 ? 32767 - i % 3 : -32768 + i % 3)};
            for (int j = 0; j < 3; j++) for (unsigned k = 0; k < sizeof ds / sizeof ds[0]; k++) {
                int32_t x = xs[j], y = ds[k];
                vx = x; vy = y;
                int32_t r_ = bl_div_i32(vx, vy), m_ = bl_mod_i32(vx, vy);
                int64_t er = y == 0 ? 0 : (int64_t)x / y, em = y == 0 ? x : (int64_t)x % y;
                if (er > INT32_MAX) er -= (int64_t)1 << 32;
                if (r_ != er || m_ != em) { if (bad < 10) printf("v32 %ld / %ld: %ld %ld\n", (long)x, (long)y, (long)r_, (long)m_); bad++; }
            }
        }
    }
    {   int32_t e[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX, INT32_MAX - 1, -2147483000};
        for (int i = 0; i < 8; i++) { int32_t x = e[i];
          if (bl_div_i32(x, 3) != x / 3 || bl_mod_i32(x, 3) != x % 3) bad++;
          if (bl_div_i32(x, 800) != x / 800 || bl_mod_i32(x, 800) != x % 800) bad++;
          if (bl_div_i32(x, 2147483647) != x / 2147483647) bad++;
          if (bl_div_i32(x, 1000000007) != x / 1000000007) bad++; } }
    printf("bad %ld\n", bad);
    return bad != 0;
}
"""


@pytest.mark.parametrize("cc", ["gcc", "clang", "tcc"])
def test_fast_divisions_agree_with_c(cc, tmp_path):
    if not shutil.which(cc):
        pytest.skip(f"{cc} not installed")
    src = tmp_path / "divt.c"
    src.write_text(CHECK)
    for opt in (["-O0"], ["-Os"], ["-O2"]):
        for small in ("0", "1"):
            exe = tmp_path / f"divt{opt[0]}{small}"
            flags = (STRICT if cc != "tcc" else ["-Wall", "-Werror"]) + opt + [f"-DBL_SMALL_DIV={small}"]
            subprocess.run([cc] + flags + ["-I", os.path.join(ROOT, "runtime_c", "include"), str(src), "-o", str(exe)],
                           check=True)
            out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
            assert out.stdout.strip().endswith("bad 0") and out.returncode == 0, (cc, opt, small, out.stdout[-2000:])
