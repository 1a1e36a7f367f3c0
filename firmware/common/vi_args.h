/* Command-line number parsing shared by the varimp programs: the whole text must be a number inside
 * [lo, hi]; otherwise a message naming the program, the option and the text goes to stderr. */
#ifndef VI_ARGS_H
#define VI_ARGS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 0 and *out set, or -1 after printing "PROG: OPT must be ..." */
int vi_parse_long(const char *prog, const char *opt, const char *text, long lo, long hi, long *out);
int vi_parse_double(const char *prog, const char *opt, const char *text, double lo, double hi, double *out);

/* The options both 1 kHz processes (varimp_ctrl, varimp_plant) take, parsed in one place. */
typedef struct vi_bus_options {
    const char *uri;      /* --can URI */
    int lockstep;         /* --lockstep */
    double duration_s;    /* --duration-s S (< 0: not given) */
    long rt_prio;         /* --rt PRIO (0: not given) */
    long spin_us;         /* --spin-us US (< 0: not given, see vi_bus_spin_us) */
    const char *auth_key; /* --auth-key FILE: authenticated frames (NULL: not given) */
} vi_bus_options;

/* How long a wait on the bus polls the socket before it sleeps [us]: --spin-us when given; else, in
 * lock-step on more than one CPU, 200 (the peer answers within tens of microseconds, and a sleeping
 * receiver costs a wake-up on each side of every round trip); else 0 (real time keeps its clock's
 * sleep; on one CPU polling only delays the peer). */
long vi_bus_spin_us(const vi_bus_options *bus);

/* getopt_long entries for them (keys 'c', 'l', 'd', 'R', 'P', 'A'), and for --check ('k') and --help ('h'), which
 * both have too and handle themselves; to put first in a program's own table. */
#define VI_BUS_LONG_OPTIONS                                                                                           \
    {"can", required_argument, 0, 'c'}, {"lockstep", no_argument, 0, 'l'}, {"duration-s", required_argument, 0, 'd'}, \
        {"rt", required_argument, 0, 'R'}, {"spin-us", required_argument, 0, 'P'}, {"check", no_argument, 0, 'k'},    \
        {"auth-key", required_argument, 0, 'A'}, {"help", no_argument, 0, 'h'},                                       \
    {                                                                                                                 \
        "version", no_argument, 0, 'V'                                                                                \
    }

/* x as a JSON number with `decimals` decimals into buf (>= 32 bytes), or null when it is NaN or Inf (JSON has
 * neither): for the programs' JSON summaries. Returns buf. */
char *vi_json_number(char *buf, double x, int decimals);

/* s as the inside of a JSON string (quotes, backslashes and control characters escaped) into dst[n],
 * truncated to fit. Returns dst. */
char *vi_json_escape(char *dst, size_t n, const char *s);

struct option;
/* getopt_long over options: the bus options are parsed into *bus; returns the key of the next other option
 * (optarg set as getopt_long sets it), -1 at the end. Like argparse, it ends the program itself for the two
 * answers that need nothing else: --version prints "PROG VERSION" and exits 0, a bad bus option value is
 * reported and exits 2 (called before anything is opened or allocated). */
int vi_next_option(int argc, char **argv, const struct option *options, const char *prog, vi_bus_options *bus);

#ifdef __cplusplus
}
#endif
#endif
