// varimp_math: a command-line probe of the firmware's math for scripts and tests.
// Reads one case per line of whitespace-separated numbers on stdin and prints one line per case.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "robot/panda_kinematics.h"

namespace {

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: varimp_math fk [--tcp]        in: q1..q7 [rad]; out: px py pz [m] and R (3x3 row-major)\n"
                 "       varimp_math jacobian [--tcp]  in: q1..q7 [rad]; out: 6x7 geometric Jacobian, row-major,\n"
                 "                                     linear rows first\n"
                 "Frames: the flange (or with --tcp the TCP) in the robot base frame O.\n"
                 "One case per stdin line; a bad line is reported on stderr with its number, exit status 1.\n");
}

// Parses exactly n finite numbers from line; returns false and names the problem otherwise.
bool parse_numbers(const char *line, double *out, int n, char *why, size_t why_size)
{
    const char *p = line;
    for (int i = 0; i < n; ++i) {
        char *end = nullptr;
        errno = 0;
        out[i] = std::strtod(p, &end);
        if (end == p) {
            std::snprintf(why, why_size, "field %d: expected %d numbers, found %d", i + 1, n, i);
            return false;
        }
        if (errno == ERANGE || !std::isfinite(out[i])) {
            std::snprintf(why, why_size, "field %d: not a finite number", i + 1);
            return false;
        }
        p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') ++p;
    if (*p != '\0') {
        std::snprintf(why, why_size, "more than %d numbers, or a non-numeric field", n);
        return false;
    }
    return true;
}

void print_row(const double *v, int n)
{
    for (int i = 0; i < n; ++i) std::printf(i ? " %.17g" : "%.17g", v[i]);
    std::printf("\n");
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc >= 2 && (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))) {
        usage(stdout);
        return 0;
    }
    if (argc < 2 || argc > 3 || (argc == 3 && std::strcmp(argv[2], "--tcp") != 0)) {
        usage(stderr);
        return 2;
    }
    const bool fk = !std::strcmp(argv[1], "fk");
    if (!fk && std::strcmp(argv[1], "jacobian") != 0) {
        std::fprintf(stderr, "varimp_math: unknown command '%s'\n", argv[1]);
        usage(stderr);
        return 2;
    }
    const vi_panda_frame frame = argc == 3 ? VI_PANDA_TCP : VI_PANDA_FLANGE;
    char line[4096], why[128];
    long line_no = 0;
    while (std::fgets(line, sizeof line, stdin)) {
        ++line_no;
        if (!std::strchr(line, '\n') && !std::feof(stdin)) {
            std::fprintf(stderr, "varimp_math: stdin line %ld: longer than %zu characters\n", line_no, sizeof line - 1);
            return 1;
        }
        double q[VI_PANDA_DOF];
        if (!parse_numbers(line, q, VI_PANDA_DOF, why, sizeof why)) {
            std::fprintf(stderr, "varimp_math %s: stdin line %ld: %s\n", argv[1], line_no, why);
            return 1;
        }
        if (fk) {
            double out[12];
            vi_panda_fk(q, frame, out, out + 3);
            print_row(out, 12);
        } else {
            double J[6 * VI_PANDA_DOF];
            vi_panda_jacobian(q, frame, J);
            print_row(J, 6 * VI_PANDA_DOF);
        }
    }
    return 0;
}
