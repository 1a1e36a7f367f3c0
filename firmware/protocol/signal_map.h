/* Named access to a DBC message's physical-value array: indices looked up once at init, so the loop
 * fills and reads frames without string compares. */
#ifndef VI_SIGNAL_MAP_H
#define VI_SIGNAL_MAP_H

#include "protocol/dbc_table.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Index of `prefix` + (i + 1) (e.g. "Q" -> Q1..Qn) for i < n into idx[]; 0, or -1 if one is missing. */
int vi_signal_series(const vi_dbc_message *m, const char *prefix, int n, int *idx);

#ifdef __cplusplus
}
#endif
#endif
