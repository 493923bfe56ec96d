/* bl_config.h: the portability knobs of runtime_c, in one place. */
#ifndef BL_CONFIG_H
#define BL_CONFIG_H

/* Generated code and runtime_c need only C99 freestanding headers. */
#include <stdint.h>
#include <stddef.h>

/* BL_INLINE marks the small helpers below (and generated code marks the program's small
 * functions with it: no loop, a short body); every C99 compiler accepts `static inline`. GCC
 * and clang are told to inline them always: most reduce to an instruction or two once their
 * constant arguments are known, and avr-gcc -Os would otherwise call some of them (a call and
 * a return for a conversion that is no instruction at all). */
#ifndef BL_INLINE
#if defined(__GNUC__)
#define BL_INLINE static inline __attribute__((always_inline))
#else
#define BL_INLINE static inline
#endif
#endif

/* BL_NOINLINE keeps a function out of its caller: generated code marks its per-behavior
 * steps with it so that no single C function grows with the whole program. */
#ifndef BL_NOINLINE
#if defined(__GNUC__)
#define BL_NOINLINE __attribute__((noinline))
#else
#define BL_NOINLINE
#endif
#endif

/* BL_ASSUME(c) tells the compiler that c holds (generated code states what it has proved:
 * the instance number of a replicated behavior is below its count), so that it may drop tests
 * that c decides (an index's bounds check in a table lookup). Where there is no way to say it,
 * it says nothing. */
#ifndef BL_ASSUME
#if defined(__clang__) || (defined(__GNUC__) && !defined(__TINYC__) && \
                           (__GNUC__ > 4 || (__GNUC__ == 4 && __GNUC_MINOR__ >= 5)))
#define BL_ASSUME(c) do { if (!(c)) __builtin_unreachable(); } while (0)
#else
#define BL_ASSUME(c) ((void)0)
#endif
#endif

/* BL_UNROLL 1 compiles the instances of a replicated behavior one by one in each tick's
 * step 2, instead of one loop over them: faster (constant addresses, no tables), larger. A
 * loop whose step runs several behaviors (instance k of each) is written out whatever
 * BL_UNROLL says: its step keeps more addresses live than an 8-bit CPU has registers. For
 * walk.bl on an ATmega2560 with avr-gcc -Os -flto (bench/firmware.py --program
 * controllers/walk.bl --mcu atmega2560, with and without -D BL_UNROLL=1): about 400 cycles a
 * tick fewer (of 14.3k) for about 1.4 KB more flash. */
#ifndef BL_UNROLL
#define BL_UNROLL 0
#endif

/* Define BL_TRACE (e.g. -DBL_TRACE) to compile in the trace hook of every program. */

#endif
