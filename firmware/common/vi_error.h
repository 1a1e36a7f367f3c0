/* Return codes of every varimp C function: 0 (or a count) on success, a negative VI_E_* on failure.
 * Each code is defined once here; vi_strerror() names it for logs and error messages. */
#ifndef VI_ERROR_H
#define VI_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

enum vi_error {
    VI_OK = 0,
    VI_E_ARG = -1,         /* bad argument: NULL, out-of-range parameter, malformed URI */
    VI_E_SYS = -2,         /* a system call failed; errno holds the cause */
    VI_E_UNSUPPORTED = -3, /* the backend or kernel lacks the feature (e.g. CAN FD on a classic socket) */
    VI_E_MALFORMED = -4,   /* a datagram or frame that is not a valid CAN frame */
    VI_E_UNKNOWN_ID = -5,  /* a CAN ID that the DBC does not define */
    VI_E_LENGTH = -6,      /* a frame whose length differs from the DBC's */
    VI_E_CRC = -7,         /* a frame whose CRC does not match its content */
    VI_E_COUNTER = -8,     /* a repeated or out-of-order rolling counter */
    VI_E_RANGE = -9,       /* a value outside its signal's DBC range */
    VI_E_NONFINITE = -10,  /* NaN or Inf where a finite number is required */
    VI_E_CLOSED = -11,     /* the link is not open */
    VI_E_AUTH = -12,       /* a frame whose authentication tag fails (MAC), or a tag without its frame */
    VI_E_FRESH = -13,      /* an authentic frame that is not fresh: another run's Session, or a Count taken before */
    VI_E_PENDING = -14     /* a frame held until its authentication tag comes (not refused yet) */
};

/* Short constant name of a return code, e.g. "VI_E_CRC"; "VI_E_?" for unknown values. */
const char *vi_strerror(int code);

#ifdef __cplusplus
}
#endif
#endif
