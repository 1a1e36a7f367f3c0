#include "protocol/signal_map.h"

#include <stdio.h>

int vi_signal_series(const vi_dbc_message *m, const char *prefix, int n, int *idx)
{
    char name[32];
    for (int i = 0; i < n; ++i) {
        snprintf(name, sizeof name, "%s%d", prefix, i + 1);
        idx[i] = vi_dbc_signal_index(m, name);
        if (idx[i] < 0) return -1;
    }
    return 0;
}
