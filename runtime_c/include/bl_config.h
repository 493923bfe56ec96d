/* bl_config.h: the portability knobs of runtime_c, in one place. */
#ifndef BL_CONFIG_H
#define BL_CONFIG_H

/* Generated code and runtime_c need only C99 freestanding headers. */
#include <stdint.h>
#include <stddef.h>

/* BL_INLINE marks the small helpers below; every C99 compiler accepts `static inline`. */
#ifndef BL_INLINE
#define BL_INLINE static inline
#endif

/* Define BL_TRACE (e.g. -DBL_TRACE) to compile in the trace hook of every program. */

#endif
