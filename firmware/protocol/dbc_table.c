#include "protocol/dbc_table.h"

#include <string.h>

const vi_dbc_message *vi_dbc_find(uint32_t id)
{
    for (size_t i = 0; i < vi_dbc_message_count; ++i)
        if (vi_dbc_messages[i].id == id) return &vi_dbc_messages[i];
    return NULL;
}

const vi_dbc_message *vi_dbc_find_name(const char *name)
{
    for (size_t i = 0; i < vi_dbc_message_count; ++i)
        if (strcmp(vi_dbc_messages[i].name, name) == 0) return &vi_dbc_messages[i];
    return NULL;
}

int vi_dbc_signal_index(const vi_dbc_message *m, const char *name)
{
    for (int i = 0; i < m->n_signals; ++i)
        if (strcmp(m->signals[i].name, name) == 0) return i;
    return -1;
}
