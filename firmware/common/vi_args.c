#include "common/vi_args.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

int vi_parse_long(const char *prog, const char *opt, const char *text, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(text, &end, 10);
    if (errno || end == text || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "%s: %s must be an integer in [%ld, %ld], got '%s'\n", prog, opt, lo, hi, text);
        return -1;
    }
    *out = v;
    return 0;
}

int vi_parse_double(const char *prog, const char *opt, const char *text, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(text, &end);
    if (errno || end == text || *end != '\0' || !isfinite(v) || v < lo || v > hi) {
        fprintf(stderr, "%s: %s must be a number in [%g, %g], got '%s'\n", prog, opt, lo, hi, text);
        return -1;
    }
    *out = v;
    return 0;
}

char *vi_json_escape(char *dst, size_t n, const char *s)
{
    size_t k = 0;
    for (; *s && k + 7 < n; ++s) {
        const unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') {
            dst[k++] = '\\';
            dst[k++] = (char)c;
        } else if (c < 0x20)
            k += (size_t)snprintf(dst + k, n - k, "\\u%04x", c);
        else
            dst[k++] = (char)c;
    }
    if (n) dst[k < n ? k : n - 1] = '\0';
    return dst;
}

char *vi_json_number(char *buf, double x, int decimals)
{
    if (isfinite(x))
        snprintf(buf, 32, "%.*f", decimals, x);
    else
        snprintf(buf, 32, "null");
    return buf;
}

long vi_bus_spin_us(const vi_bus_options *bus)
{
    if (bus->spin_us >= 0) return bus->spin_us;
    return bus->lockstep && sysconf(_SC_NPROCESSORS_ONLN) > 1 ? 200 : 0;
}

int vi_next_option(int argc, char **argv, const struct option *options, const char *prog, vi_bus_options *bus)
{
    for (;;) {
        const int key = getopt_long(argc, argv, "h", options, NULL);
        switch (key) {
        case 'c': bus->uri = optarg; break;
        case 'l': bus->lockstep = 1; break;
        case 'd':
            if (vi_parse_double(prog, "--duration-s", optarg, 1e-3, 1e6, &bus->duration_s)) exit(2);
            break;
        case 'R':
            if (vi_parse_long(prog, "--rt", optarg, 1, 99, &bus->rt_prio)) exit(2);
            break;
        case 'P':
            if (vi_parse_long(prog, "--spin-us", optarg, 0, 100000, &bus->spin_us)) exit(2);
            break;
        case 'A': bus->auth_key = optarg; break;
        case 'V': printf("%s %s\n", prog, VARIMP_VERSION); exit(0);
        default: return key;
        }
    }
}
