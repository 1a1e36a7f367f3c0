/* python-can's udp_multicast wire format: one CAN frame per UDP datagram, a msgpack map of 11 keys in
 * this order: timestamp (float64 [s]), arbitration_id, is_extended_id, is_remote_frame, is_error_frame,
 * channel (nil or str), dlc (length in bytes), data (bin), is_fd, bitrate_switch, error_state_indicator.
 * The encoder writes the bytes python-can's pack_message writes for the same frame (channel nil).
 * The decoder is strict, like python-can's Message(check=True): unknown or repeated keys, dlc != length,
 * dlc > 8 without is_fd, an ID beyond its width, or any msgpack it cannot account for is refused. */
#ifndef VI_UDPMC_CODEC_H
#define VI_UDPMC_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "io/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_UDPMC_MAX_DATAGRAM = 256 }; /* an encoded 64-byte frame is at most 220 bytes */

/* Encodes f into buf[cap]; returns the datagram length or VI_E_ARG / VI_E_MALFORMED (invalid frame). */
int vi_udpmc_encode(const vi_can_frame *f, double timestamp_s, uint8_t *buf, size_t cap);

/* Decodes one datagram. Returns VI_OK, VI_E_MALFORMED (not a frame in this format), or
 * VI_E_UNSUPPORTED (a well-formed remote or error frame, which varimp does not use). */
int vi_udpmc_decode(const uint8_t *buf, size_t n, vi_can_frame *f, double *timestamp_s);

#ifdef __cplusplus
}
#endif
#endif
