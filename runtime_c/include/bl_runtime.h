/* bl_runtime.h: everything generated C may call. One header, no globals, no allocation.
 *
 * Integer arithmetic here is the language's, not C's: every operation on every width has one
 * result on every target (docs/language.md, "Numbers"). Operations are done in unsigned
 * arithmetic of the operand's width or wider, where C defines wrap-around, and converted back
 * to the signed type without relying on implementation-defined conversions (except where the
 * compiler documents them as needed: BL_TO_SIGNED and BL_SAR below).
 */
#ifndef BL_RUNTIME_H
#define BL_RUNTIME_H

#include "bl_config.h"

#define BL_RUNTIME_VERSION 1

/* Two implementation-defined corners of C, written portably unless the compiler documents
 * them: a value u of the unsigned type U converted to the signed T of the same width (the
 * value modulo 2^N), and the right shift of a negative value (the sign copied in). GCC and
 * clang define both so, and then a plain conversion and a plain >> are the fast spelling. */
#if defined(__GNUC__)
#define BL_TO_SIGNED(T, U, TMAX, u) ((T)(u))
#define BL_SAR(T, a, c) ((T)((a) >> (c)))
#else
#define BL_TO_SIGNED(T, U, TMAX, u) ((u) <= (U)(TMAX) ? (T)(u) : (T)(-(T)(U)(~(u)) - 1))
#define BL_SAR(T, a, c) ((a) < 0 ? (T)~(T)((T)~(a) >> (c)) : (T)((a) >> (c)))
#endif

/* ---- signed integers: N suffix, T type, U unsigned of same width, W working unsigned -- */
#define BL_SIGNED_OPS(N, T, U, W, BITS, TMAX)                                              \
    BL_INLINE T bl_wrap_##N(W x) {                                                          \
        U u = (U)x;                                                                         \
        return BL_TO_SIGNED(T, U, TMAX, u);                                                 \
    }                                                                                       \
    BL_INLINE T bl_add_##N(T a, T b) { return bl_wrap_##N((W)(U)a + (W)(U)b); }             \
    BL_INLINE T bl_sub_##N(T a, T b) { return bl_wrap_##N((W)(U)a - (W)(U)b); }             \
    BL_INLINE T bl_mul_##N(T a, T b) { return bl_wrap_##N((W)(U)a * (W)(U)b); }             \
    BL_INLINE T bl_neg_##N(T a) { return bl_wrap_##N((W)0 - (W)(U)a); }                     \
    BL_INLINE T bl_shl_##N(T a, uint8_t c) {                                                \
        return c >= BITS ? (T)0 : bl_wrap_##N((W)(U)a << c);                                \
    }                                                                                       \
    BL_INLINE T bl_shr_##N(T a, uint8_t c) {                                                \
        if (c >= BITS) return a < 0 ? (T)-1 : (T)0;                                         \
        return BL_SAR(T, a, c);                                                             \
    }                                                                                       \
    BL_INLINE T bl_abs_##N(T a) { return a < 0 ? bl_neg_##N(a) : a; }                       \
    /* the wrapped result, and the limit where it wrapped: a and b of one sign (of two, for  \
     * sat_sub) and a result of the other. No signed arithmetic for the compiler to reason   \
     * about (avr-gcc 5 warned, -Wstrict-overflow, where its 16-bit int sums TMAX + b). */     \
    BL_INLINE T bl_sat_add_##N(T a, T b) {                                                  \
        T r = bl_add_##N(a, b);                                                             \
        if ((a < 0) == (b < 0) && (r < 0) != (a < 0)) return a < 0 ? (T)(-TMAX - 1) : (T)TMAX; \
        return r;                                                                           \
    }                                                                                       \
    BL_INLINE T bl_sat_sub_##N(T a, T b) {                                                  \
        T r = bl_sub_##N(a, b);                                                             \
        if ((a < 0) != (b < 0) && (r < 0) != (a < 0)) return a < 0 ? (T)(-TMAX - 1) : (T)TMAX; \
        return r;                                                                           \
    }                                                                                       \
    BL_INLINE T bl_f2i_##N(double x) {                                                      \
        if (x != x) return 0;                                                               \
        if (x >= (double)TMAX) return (T)TMAX;                                              \
        if (x <= -(double)TMAX - 1.0) return (T)(-TMAX - 1);                                \
        return (T)x;                                                                        \
    }

/* ---- unsigned integers --------------------------------------------------------------- */
#define BL_UNSIGNED_OPS(N, T, W, BITS, TMAX)                                                \
    BL_INLINE T bl_wrap_##N(W x) { return (T)x; }                                           \
    BL_INLINE T bl_add_##N(T a, T b) { return (T)((W)a + (W)b); }                           \
    BL_INLINE T bl_sub_##N(T a, T b) { return (T)((W)a - (W)b); }                           \
    BL_INLINE T bl_mul_##N(T a, T b) { return (T)((W)a * (W)b); }                           \
    BL_INLINE T bl_div_##N(T a, T b) { return b == 0 ? (T)0 : (T)(a / b); }                 \
    BL_INLINE T bl_mod_##N(T a, T b) { return b == 0 ? a : (T)(a % b); }                    \
    BL_INLINE T bl_shl_##N(T a, uint8_t c) { return c >= BITS ? (T)0 : (T)((W)a << c); }    \
    BL_INLINE T bl_shr_##N(T a, uint8_t c) { return c >= BITS ? (T)0 : (T)(a >> c); }       \
    BL_INLINE T bl_sat_add_##N(T a, T b) {                                                  \
        T r = (T)((W)a + (W)b);                                                             \
        return r < a ? (T)TMAX : r;                                                         \
    }                                                                                       \
    BL_INLINE T bl_sat_sub_##N(T a, T b) { return a < b ? (T)0 : (T)(a - b); }              \
    BL_INLINE T bl_f2i_##N(double x) {                                                      \
        if (x != x || x <= 0.0) return 0;                                                   \
        if (x >= (double)TMAX) return (T)TMAX;                                              \
        return (T)x;                                                                        \
    }

/* ---- min, max, clamp for every numeric C type ----------------------------------------- */
#define BL_ORDER_OPS(N, T)                                                                  \
    BL_INLINE T bl_min_##N(T a, T b) { return a < b ? a : b; }                              \
    BL_INLINE T bl_max_##N(T a, T b) { return a > b ? a : b; }                              \
    BL_INLINE T bl_clamp_##N(T x, T lo, T hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* 8- and 16-bit operations work in `unsigned int` (at least 16 bits, wrapping, and never
 * promoted to a signed type), which is the fast native width of 8- and 16-bit targets. */
BL_SIGNED_OPS(i8, int8_t, uint8_t, unsigned int, 8, 127)
BL_SIGNED_OPS(i16, int16_t, uint16_t, unsigned int, 16, 32767)
BL_SIGNED_OPS(i32, int32_t, uint32_t, uint32_t, 32, INT32_C(2147483647))
BL_SIGNED_OPS(i64, int64_t, uint64_t, uint64_t, 64, INT64_C(9223372036854775807))
BL_UNSIGNED_OPS(u8, uint8_t, unsigned int, 8, 255u)
BL_UNSIGNED_OPS(u16, uint16_t, unsigned int, 16, 65535u)
BL_UNSIGNED_OPS(u32, uint32_t, uint32_t, 32, UINT32_C(4294967295))
BL_UNSIGNED_OPS(u64, uint64_t, uint64_t, 64, UINT64_C(18446744073709551615))
BL_ORDER_OPS(i8, int8_t)
BL_ORDER_OPS(i16, int16_t)
BL_ORDER_OPS(i32, int32_t)
BL_ORDER_OPS(i64, int64_t)
BL_ORDER_OPS(u8, uint8_t)
BL_ORDER_OPS(u16, uint16_t)
BL_ORDER_OPS(u32, uint32_t)
BL_ORDER_OPS(u64, uint64_t)
BL_ORDER_OPS(f32, float)
BL_ORDER_OPS(f64, double)
BL_INLINE float bl_abs_f32(float a) { return a < 0.0f ? -a : a; }
BL_INLINE double bl_abs_f64(double a) { return a < 0.0 ? -a : a; }

/* ---- division by a constant --------------------------------------------------------- */
#ifndef BL_SMALL_DIV   /* the AVR's forms of the divisions (see "division by a variable") */
#if defined(__AVR__)
#define BL_SMALL_DIV 1
#else
#define BL_SMALL_DIV 0
#endif
#endif
/* bl_divk_N(a, d, m, p) is a / d and bl_modk_N(a, d, m, p) is a % d for a constant d >= 2 that
 * T holds, as bl_div_N and bl_mod_N give them (truncated toward zero; the remainder takes the
 * dividend's sign): generated code writes them with m and p from the compiler. A power of two
 * d = 2^p is a shift (m = 0). Otherwise n / d is (n * m) >> p for every magnitude n of T: a
 * 16-bit product for 8 bits, 32 for 16, the high half of a 64-bit one for 32 (p >= the width
 * of T in each case: the compiler's div_magic starts there); where
 * no m fits, m is 0 and a 32-bit T divides. The compiler writes bl_neg_N(bl_divk_N(a, -d, m, p))
 * for a negative d. */
/* (the product's high half first, then the rest of the shift in the narrow type: p is at least
 * the width, and an 8-bit CPU shifts a 32-bit value one bit at a time, in a loop) */
BL_INLINE uint8_t bl_udivk_8(uint8_t n, uint8_t d, uint8_t m, uint8_t p) {
    return (d & (d - 1u)) == 0u ? (uint8_t)(n >> p)
                                : (uint8_t)((uint8_t)(((unsigned int)n * m) >> 8) >> (p - 8u));
}
BL_INLINE uint16_t bl_udivk_16(uint16_t n, uint16_t d, uint16_t m, uint8_t p) {
    return (d & (d - 1u)) == 0u ? (uint16_t)(n >> p)
                                : (uint16_t)((uint16_t)(((uint32_t)n * m) >> 16) >> (p - 16u));
}
/* the high half of a 32 x 32-bit product: under BL_SMALL_DIV from four 16 x 16 -> 32 ones (on the
 * AVR a 64-bit product and its shift are libgcc calls and a loop, about 170 cycles) */
BL_INLINE uint32_t bl_umulhi_32(uint32_t a, uint32_t b) {
#if BL_SMALL_DIV
    uint16_t a0 = (uint16_t)a, a1 = (uint16_t)(a >> 16), b0 = (uint16_t)b, b1 = (uint16_t)(b >> 16);
    uint32_t p01 = (uint32_t)a0 * b1, p10 = (uint32_t)a1 * b0;
    uint32_t mid = (((uint32_t)a0 * b0) >> 16) + (uint16_t)p01 + (uint16_t)p10;  /* < 3 * 2^16 */
    return (uint32_t)a1 * b1 + (p01 >> 16) + (p10 >> 16) + (mid >> 16);
#else
    return (uint32_t)(((uint64_t)a * b) >> 32);
#endif
}
BL_INLINE uint32_t bl_udivk_32(uint32_t n, uint32_t d, uint32_t m, uint8_t p) {
    if ((d & (d - 1u)) == 0u) return n >> p;
    if (m == 0u) return n / d;
    return bl_umulhi_32(n, m) >> (p - 32u);
}
BL_INLINE uint8_t bl_divk_u8(uint8_t a, uint8_t d, uint8_t m, uint8_t p) { return bl_udivk_8(a, d, m, p); }
BL_INLINE uint16_t bl_divk_u16(uint16_t a, uint16_t d, uint16_t m, uint8_t p) {
    return bl_udivk_16(a, d, m, p);
}
BL_INLINE uint32_t bl_divk_u32(uint32_t a, uint32_t d, uint32_t m, uint8_t p) {
    return bl_udivk_32(a, d, m, p);
}
BL_INLINE int8_t bl_divk_i8(int8_t a, uint8_t d, uint8_t m, uint8_t p) {
    if (a >= 0) return (int8_t)bl_udivk_8((uint8_t)a, d, m, p);
    return (int8_t)-(int8_t)bl_udivk_8((uint8_t)(0u - (uint8_t)a), d, m, p);
}
BL_INLINE int16_t bl_divk_i16(int16_t a, uint16_t d, uint16_t m, uint8_t p) {
    if (a >= 0) return (int16_t)bl_udivk_16((uint16_t)a, d, m, p);
    return (int16_t)-(int16_t)bl_udivk_16((uint16_t)(0u - (uint16_t)a), d, m, p);
}
BL_INLINE int32_t bl_divk_i32(int32_t a, uint32_t d, uint32_t m, uint8_t p) {
    if (a >= 0) return (int32_t)bl_udivk_32((uint32_t)a, d, m, p);
    return -(int32_t)bl_udivk_32((uint32_t)0u - (uint32_t)a, d, m, p);
}
/* a - (a / d) * d: |(a / d) * d| <= |a|, so no step overflows */
BL_INLINE uint8_t bl_modk_u8(uint8_t a, uint8_t d, uint8_t m, uint8_t p) {
    return (uint8_t)((unsigned int)a - (unsigned int)bl_udivk_8(a, d, m, p) * d);
}
BL_INLINE uint16_t bl_modk_u16(uint16_t a, uint16_t d, uint16_t m, uint8_t p) {
    return (uint16_t)((unsigned int)a - (unsigned int)bl_udivk_16(a, d, m, p) * d);
}
BL_INLINE uint32_t bl_modk_u32(uint32_t a, uint32_t d, uint32_t m, uint8_t p) {
    return a - bl_udivk_32(a, d, m, p) * d;
}
BL_INLINE int8_t bl_modk_i8(int8_t a, uint8_t d, uint8_t m, uint8_t p) {
    return (int8_t)(a - bl_divk_i8(a, d, m, p) * (int)d);
}
BL_INLINE int16_t bl_modk_i16(int16_t a, uint16_t d, uint16_t m, uint8_t p) {
    return (int16_t)(a - bl_divk_i16(a, d, m, p) * (int)d);
}
BL_INLINE int32_t bl_modk_i32(int32_t a, uint32_t d, uint32_t m, uint8_t p) {
    return a - bl_divk_i32(a, d, m, p) * (int32_t)d;
}

/* ---- division by a variable -------------------------------------------------------- */
/* bl_div_N(a, b) and bl_mod_N(a, b) for a signed N: truncated toward zero, the remainder with
 * the dividend's sign, a / 0 == 0, a % 0 == a, and the most negative a / -1 wraps (to itself).
 * Two faster ways to the same values, where they apply:
 * - a divisor the C compiler knows although blc did not (a parameter, in firmware built with
 *   BL_PARAMS_FIXED: walk.bl's load / load_ref) is the multiply and shift of bl_divk_N, with
 *   (m, p) folded from d >= 2 here: p = BITS - 1 + ceil(log2 d), m = ceil(2^p / d). A
 *   magnitude n is at most 2^(BITS-1) and e = m d - 2^p < d, so n e < 2^(BITS-1) d <= 2^p,
 *   div_magic's condition (blc/emit_c.py), and m < 2^BITS when d is not a power of two (a
 *   power of two is a shift). avr-gcc -Os leaves a division by a constant a libgcc loop.
 * - BL_SMALL_DIV (on by default on the AVR, where an i16 division is a libgcc loop of about
 *   240 cycles): an i16 divisor of 1 to 16 (the count a sum is averaged over: the legs on the
 *   ground) multiplies by its reciprocal from a table of div_magic's (m, p) for magnitudes up
 *   to 32768 (2^(16-k), 16 for d = 2^k), in one function shared by every division: about 70
 *   cycles. An i32 division whose dividend and divisor both lie in i16 (a sum of i16 readings
 *   over a count: walk.bl's LegCheck means) is the i16 division, about 240 cycles (or 70) for
 *   the 32-bit loop's 580. */
#if defined(__GNUC__) && !defined(__TINYC__)
#define BL_CLOG2_(d) (64 - __builtin_clzll((unsigned long long)(d) - 1u))
#define BL_KP_(BITS, d) ((((d) & ((d) - 1)) == 0) ? BL_CLOG2_(d) : (BITS) - 1 + BL_CLOG2_(d))
#define BL_KM_(BITS, d) \
    ((((d) & ((d) - 1)) == 0) ? 0u : ((UINT64_C(1) << BL_KP_(BITS, d)) + (uint64_t)(d) - 1u) / (uint64_t)(d))
#define BL_KDIV_(OP, N, UT, BITS, a, b)                                                      \
    if (__builtin_constant_p(b) && (b) >= 2)                                                \
        return bl_##OP##k_##N(a, (UT)(b), (UT)BL_KM_(BITS, b), (uint8_t)BL_KP_(BITS, b));
#else
#define BL_KDIV_(OP, N, UT, BITS, a, b)
#endif
#if BL_SMALL_DIV
#if defined(__GNUC__)
__attribute__((noinline, unused))
#endif
static int16_t bl_sdiv16_small(int16_t a, uint8_t d) {   /* 1 <= d <= 16 */
    static const uint16_t m[15] = {32768u, 43691u, 16384u, 26215u, 43691u, 18725u, 8192u,
                                   58255u, 26215u, 47663u, 43691u, 20165u, 18725u, 34953u, 4096u};
    static const uint8_t p[15] = {16, 17, 16, 17, 18, 17, 16, 19, 18, 19, 19, 18, 18, 19, 16};
    uint16_t n = a < 0 ? (uint16_t)(0u - (uint16_t)a) : (uint16_t)a;
    if (d == 1u) return a;
    uint16_t q = (uint16_t)((uint16_t)(((uint32_t)n * m[d - 2u]) >> 16) >> (p[d - 2u] - 16u));
    return a < 0 ? bl_neg_i16((int16_t)q) : (int16_t)q;     /* q <= 16384 */
}
#define BL_SMALL_(OP, N, a, b)                                                              \
    if ((uint16_t)((uint16_t)(b) - 1u) <= 15u) return BL_SMALL_##OP##_(a, b);
#define BL_SMALL_div_(a, b) bl_sdiv16_small(a, (uint8_t)(b))
#define BL_SMALL_mod_(a, b) (int16_t)((a) - bl_sdiv16_small(a, (uint8_t)(b)) * (int)(b))
/* an i32 division whose operands both lie in i16 (b not -1: that came first) is the i16 one, the
 * same quotient and remainder */
#define BL_FITS16_(x) ((uint32_t)(x) + 32768u <= 65535u)
#define BL_NARROW_(OP, N, a, b)                                                              \
    if (BL_FITS16_(a) && BL_FITS16_(b)) return (int32_t)bl_##OP##_i16((int16_t)(a), (int16_t)(b));
#else
#define BL_SMALL_(OP, N, a, b)
#define BL_NARROW_(OP, N, a, b)
#endif
#define BL_NOSMALL_(OP, N, a, b)
#define BL_SIGNED_DIVS(N, T, UT, BITS, KDIV, SMALL)                                         \
    BL_INLINE T bl_div_##N(T a, T b) {                                                      \
        if (b == 0) return 0;                                                               \
        if (b == -1) return bl_neg_##N(a);                                                  \
        KDIV(div, N, UT, BITS, a, b)                                                        \
        SMALL(div, N, a, b)                                                                 \
        return (T)(a / b);                                                                  \
    }                                                                                       \
    BL_INLINE T bl_mod_##N(T a, T b) {                                                      \
        if (b == 0) return a;                                                               \
        if (b == -1) return 0;                                                              \
        KDIV(mod, N, UT, BITS, a, b)                                                        \
        SMALL(mod, N, a, b)                                                                 \
        return (T)(a % b);                                                                  \
    }
#define BL_NOKDIV_(OP, N, UT, BITS, a, b)
BL_SIGNED_DIVS(i8, int8_t, uint8_t, 8, BL_KDIV_, BL_NOSMALL_)
BL_SIGNED_DIVS(i16, int16_t, uint16_t, 16, BL_KDIV_, BL_SMALL_)
BL_SIGNED_DIVS(i32, int32_t, uint32_t, 32, BL_KDIV_, BL_NARROW_)
BL_SIGNED_DIVS(i64, int64_t, uint64_t, 64, BL_NOKDIV_, BL_NOSMALL_)

/* ---- fixed point: storage S of 8, 16 or 32 bits; products and quotients in 32 or 64 ---- */
BL_INLINE int32_t bl_sar_i32(int32_t x, uint8_t c) { return bl_shr_i32(x, c); }
BL_INLINE int64_t bl_sar_i64(int64_t x, uint8_t c) { return bl_shr_i64(x, c); }
BL_INLINE int8_t bl_fxmul_i8(int8_t a, int8_t b, uint8_t f) {
    return bl_wrap_i8((uint32_t)bl_sar_i32((int32_t)a * (int32_t)b, f));
}
BL_INLINE int16_t bl_fxmul_i16(int16_t a, int16_t b, uint8_t f) {
    return bl_wrap_i16((uint32_t)bl_sar_i32((int32_t)a * (int32_t)b, f));
}
BL_INLINE int32_t bl_fxmul_i32(int32_t a, int32_t b, uint8_t f) {
    return bl_wrap_i32((uint32_t)bl_sar_i64((int64_t)a * (int64_t)b, f));
}
BL_INLINE int8_t bl_fxdiv_i8(int8_t a, int8_t b, uint8_t f) {
    return b == 0 ? 0 : bl_wrap_i8((uint32_t)(((int32_t)a * ((int32_t)1 << f)) / b));
}
BL_INLINE int16_t bl_fxdiv_i16(int16_t a, int16_t b, uint8_t f) {
    return b == 0 ? 0 : bl_wrap_i16((uint32_t)(((int32_t)a * ((int32_t)1 << f)) / b));
}
BL_INLINE int32_t bl_fxdiv_i32(int32_t a, int32_t b, uint8_t f) {
    return b == 0 ? 0 : bl_wrap_i32((uint32_t)(uint64_t)(((int64_t)a * ((int64_t)1 << f)) / b));
}

/* ---- durations ------------------------------------------------------------------------ */
/* A duration as a tick count: its value in ticks, milliseconds (rounded up to whole ticks) or
 * seconds, 0 when negative, and at most 0xFFFFFFFF ticks (saturating, never wrapping). A value
 * of a signed type of up to 32 bits comes through bl_ticks, a u32 as it is, a 64-bit one through
 * bl_ticks_nonneg64 and the *64 forms. */
BL_INLINE uint32_t bl_ticks(int32_t v) { return v < 0 ? 0u : (uint32_t)v; }
BL_INLINE uint32_t bl_ticks_ms(uint32_t u, uint32_t hz) {
    uint32_t q = u / 1000u, r = ((u % 1000u) * hz + 999u) / 1000u; /* r <= hz */
    return q > (UINT32_C(0xFFFFFFFF) - r) / hz ? UINT32_C(0xFFFFFFFF) : q * hz + r;
}
BL_INLINE uint32_t bl_ticks_s(uint32_t u, uint32_t hz) {
    return u > UINT32_C(0xFFFFFFFF) / hz ? UINT32_C(0xFFFFFFFF) : u * hz;
}
BL_INLINE uint64_t bl_ticks_nonneg64(int64_t v) { return v < 0 ? 0u : (uint64_t)v; }
BL_INLINE uint32_t bl_ticks_u64(uint64_t u) {
    return u > UINT32_C(0xFFFFFFFF) ? UINT32_C(0xFFFFFFFF) : (uint32_t)u;
}
BL_INLINE uint32_t bl_ticks_ms64(uint64_t u, uint32_t hz) {
    uint64_t q = u / 1000u;
    uint32_t r = (uint32_t)(((u % 1000u) * hz + 999u) / 1000u);
    return q > (UINT32_C(0xFFFFFFFF) - r) / hz ? UINT32_C(0xFFFFFFFF) : (uint32_t)q * hz + r;
}
BL_INLINE uint32_t bl_ticks_s64(uint64_t u, uint32_t hz) {
    return u > UINT32_C(0xFFFFFFFF) / hz ? UINT32_C(0xFFFFFFFF) : (uint32_t)u * hz;
}
/* A window or timer always lasts at least the tick that started it. */
BL_INLINE uint32_t bl_at_least1(uint32_t t) { return t ? t : 1u; }

/* ---- the trace hook (compiled in with -DBL_TRACE) ------------------------------------- */
typedef struct bl_trace_event {
    uint32_t tick;    /* tick number, from 0 */
    uint16_t kind;    /* BL_TRACE_DELIVER, BL_TRACE_STATE, ... (below) */
    uint16_t what;    /* which sink, instance, node, output or module (manifest "trace") */
    int32_t who;      /* kind-dependent, below */
    int64_t value;    /* the message's value for scalar messages (fixed point: raw), else 0 */
} bl_trace_event;
typedef void (*bl_trace_fn)(void *user, const bl_trace_event *ev);

/* what: sink id. who: index of the winning wire in the sink's "from" list, BL_TRACE_NODE +
 * node id when a suppressor's message took its place, -1 for an output's own message. */
#define BL_TRACE_DELIVER 1
/* what: instance id. who: the number of the state its machine entered. */
#define BL_TRACE_STATE 2
/* what: node id. who: ticks its window has left after this tick (sent each open tick). */
#define BL_TRACE_WINDOW 3
/* what: output id ("trace.outputs"). A behavior sent on an output port, before its nodes. */
#define BL_TRACE_SEND 4
/* what: instance id. who: timer number * 4 + BL_TIMER_START/STOP/EXPIRE; value: ticks. */
#define BL_TRACE_TIMER 5
/* what: module index ("trace.modules"). who: 1 activated, 0 deactivated. */
#define BL_TRACE_MODULE 6
#define BL_TIMER_START 0
#define BL_TIMER_STOP 1
#define BL_TIMER_EXPIRE 2
#define BL_TRACE_NODE 0x10000

#endif
