/* The finite check every law applies to its inputs, shared by the C and C++ laws. */
#ifndef VI_FINITE_H
#define VI_FINITE_H

#include <math.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 1 if all n values are finite (no NaN, no Inf), else 0. */
static inline int vi_all_finite(const double *v, size_t n)
{
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

#ifdef __cplusplus
}
#endif
#endif
