/* The GMR model file shared by the teaching tools (tools/varimp_tools/gmr_model.py writes it) and the
 * controller. Text, one key per line, in this order:
 *
 *   varimp-gmr 1                       format name and version
 *   input_dim D                        1..6
 *   input NAME_1 ... NAME_D            meaning of the inputs, e.g. px_m py_m pz_m (TCP in O)
 *   output chol_lower_rowwise          the 6 outputs: L11 L21 L22 L31 L32 L33 of CDS = L L^T
 *   components K                       1..16
 *   l_diag_min X  cond_max X  eig_max X    one per line: the SPD floors (see gmr.h)
 *   component k, weight W, mean (D+6 numbers), covariance ((D+6)^2 numbers, row-major)   for k = 1..K
 *   crc32 HHHHHHHH                     CRC-32 (zlib) of every byte before this line, 8 hex digits
 *
 * The parser checks the checksum first, then syntax, then hands the numbers to vi_gmr_init; every
 * refusal names the file, the line and what is wrong. */
#ifndef VI_GMR_MODEL_H
#define VI_GMR_MODEL_H

#include <stddef.h>

#include "laws/gmr.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_GMR_MODEL_VERSION = 1, VI_GMR_MODEL_MAX_BYTES = 1 << 20 };

/* CRC-32 (IEEE 802.3, reflected, as zlib.crc32) of n bytes, continued from crc (start with 0). */
unsigned long vi_crc32(unsigned long crc, const unsigned char *data, size_t n);

/* Parses text[n] (name is the file name used in messages) into *m. VI_OK, or a negative code with a
 * message "NAME:LINE: ..." in err[err_size]. */
int vi_gmr_model_parse(const char *text, size_t n, const char *name, vi_gmr_model *m, char *err, size_t err_size);

/* Reads and parses the file at path (at most VI_GMR_MODEL_MAX_BYTES; init only: uses stdio). */
int vi_gmr_model_load(const char *path, vi_gmr_model *m, char *err, size_t err_size);
/* The same, also giving the parameters as read (params may be NULL): what a microcontroller build, which
 * has no file system, compiles in as a struct and hands to vi_gmr_init (tests/m7/golden_gen.cpp). */
int vi_gmr_model_load_params(const char *path, vi_gmr_model *m, vi_gmr_params *params, char *err, size_t err_size);

#ifdef __cplusplus
}
#endif
#endif
