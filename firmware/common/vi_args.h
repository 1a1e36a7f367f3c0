/* Command-line number parsing shared by the varimp programs: the whole text must be a number inside
 * [lo, hi]; otherwise a message naming the program, the option and the text goes to stderr. */
#ifndef VI_ARGS_H
#define VI_ARGS_H

#ifdef __cplusplus
extern "C" {
#endif

/* 0 and *out set, or -1 after printing "PROG: OPT must be ..." */
int vi_parse_long(const char *prog, const char *opt, const char *text, long lo, long hi, long *out);
int vi_parse_double(const char *prog, const char *opt, const char *text, double lo, double hi, double *out);

#ifdef __cplusplus
}
#endif
#endif
