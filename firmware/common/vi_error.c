#include "vi_error.h"

const char *vi_strerror(int code)
{
    switch (code) {
    case VI_OK: return "VI_OK";
    case VI_E_ARG: return "VI_E_ARG";
    case VI_E_SYS: return "VI_E_SYS";
    case VI_E_UNSUPPORTED: return "VI_E_UNSUPPORTED";
    case VI_E_MALFORMED: return "VI_E_MALFORMED";
    case VI_E_UNKNOWN_ID: return "VI_E_UNKNOWN_ID";
    case VI_E_LENGTH: return "VI_E_LENGTH";
    case VI_E_CRC: return "VI_E_CRC";
    case VI_E_COUNTER: return "VI_E_COUNTER";
    case VI_E_RANGE: return "VI_E_RANGE";
    case VI_E_NONFINITE: return "VI_E_NONFINITE";
    case VI_E_CLOSED: return "VI_E_CLOSED";
    case VI_E_AUTH: return "VI_E_AUTH";
    case VI_E_FRESH: return "VI_E_FRESH";
    case VI_E_PENDING: return "VI_E_PENDING";
    default: return code > 0 ? "VI_OK" : "VI_E_?";
    }
}
