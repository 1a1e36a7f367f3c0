// varimp_math: a command-line probe of the firmware's math for scripts and tests.
// Reads one case per line of whitespace-separated numbers on stdin and prints one line per case.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/vi_args.h"
#include "common/vi_error.h"
#include "laws/gmr_model.h"
#include "laws/lqr_gains.h"
#include "robot/panda_dynamics.h"
#include "robot/panda_kinematics.h"

namespace {

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: varimp_math fk [--tcp]        in: q1..q7 [rad]; out: px py pz [m] and R (3x3 row-major)\n"
                 "       varimp_math jacobian [--tcp]  in: q1..q7 [rad]; out: 6x7 geometric Jacobian, row-major,\n"
                 "                                     linear rows first\n"
                 "       varimp_math mass              in: q1..q7 [rad]; out: 7x7 joint-space mass matrix [kg m^2]\n"
                 "       varimp_math lambda [--tcp]    in: q1..q7 [rad]; out: 6x6 Cartesian inertia (J M^-1 J^T)^-1,\n"
                 "                                     linear rows first; a singular q is an error\n"
                 "       varimp_math feedforward [--tcp]  in: q1..q7 [rad], dq1..dq7 [rad/s], v_d (6) [m/s, rad/s],\n"
                 "                                     a_d (6) [m/s^2, rad/s^2]; out: paper 1's eq. 24 feedforward\n"
                 "                                     Lambda a_d + mu v_d (6) [N, Nm]; a singular q is an error\n"
                 "       varimp_math lqr --r R --dt DT in: q11 q12 q13 q22 q23 q33 of an SPD Q; out: K then D,\n"
                 "                                     each 3x3 row-major, from the LQR gain table for r, dt [s]\n"
                 "       varimp_math gmr --model FILE  in: the model's input vector; out: CDS 3x3 row-major\n"
                 "       varimp_math gmr-raw --model FILE   in: as gmr; out: the 6 regressed Cholesky entries\n"
                 "                                     before the SPD floors, then the K weights h_k\n"
                 "       varimp_math --version\n"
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

enum class Command { Fk, Jacobian, Mass, Lambda, Feedforward, Lqr, Gmr, GmrRaw };

struct Options {
    Command command = Command::Fk;
    vi_panda_frame frame = VI_PANDA_FLANGE;
    double r = 1e-6, dt_s = VI_CONTROL_PERIOD_S;
    const char *model = nullptr;
};

// 0 ok, 2 bad arguments (message printed)
int parse_options(int argc, char **argv, Options &o)
{
    if (!std::strcmp(argv[1], "fk"))
        o.command = Command::Fk;
    else if (!std::strcmp(argv[1], "jacobian"))
        o.command = Command::Jacobian;
    else if (!std::strcmp(argv[1], "mass"))
        o.command = Command::Mass;
    else if (!std::strcmp(argv[1], "lambda"))
        o.command = Command::Lambda;
    else if (!std::strcmp(argv[1], "feedforward"))
        o.command = Command::Feedforward;
    else if (!std::strcmp(argv[1], "lqr"))
        o.command = Command::Lqr;
    else if (!std::strcmp(argv[1], "gmr"))
        o.command = Command::Gmr;
    else if (!std::strcmp(argv[1], "gmr-raw"))
        o.command = Command::GmrRaw;
    else {
        std::fprintf(stderr, "varimp_math: unknown command '%s'\n", argv[1]);
        return 2;
    }
    for (int i = 2; i < argc; ++i) {
        const bool kinematic = o.command == Command::Fk || o.command == Command::Jacobian ||
                               o.command == Command::Lambda || o.command == Command::Feedforward;
        const bool gmr = o.command == Command::Gmr || o.command == Command::GmrRaw;
        if (kinematic && !std::strcmp(argv[i], "--tcp")) {
            o.frame = VI_PANDA_TCP;
        } else if (gmr && i + 1 < argc && !std::strcmp(argv[i], "--model")) {
            o.model = argv[++i];
        } else if (o.command == Command::Lqr && i + 1 < argc && !std::strcmp(argv[i], "--r")) {
            if (vi_parse_double("varimp_math", "--r", argv[++i], 1e-12, 1e6, &o.r)) return 2;
        } else if (o.command == Command::Lqr && i + 1 < argc && !std::strcmp(argv[i], "--dt")) {
            if (vi_parse_double("varimp_math", "--dt", argv[++i], 1e-7, 1.0, &o.dt_s)) return 2;
        } else {
            std::fprintf(stderr, "varimp_math %s: unknown or incomplete option '%s'\n", argv[1], argv[i]);
            return 2;
        }
    }
    if ((o.command == Command::Gmr || o.command == Command::GmrRaw) && !o.model) {
        std::fprintf(stderr, "varimp_math %s: --model FILE is required\n", argv[1]);
        return 2;
    }
    return 0;
}

// One input row through the command: its output row printed; false after reporting why not.
bool eval_row(const Options &o, const vi_lqr_table &table, const vi_gmr_model &model, const double *in, long line_no)
{
    switch (o.command) {
    case Command::Fk: {
        double out[12];
        vi_panda_fk(in, o.frame, out, out + 3);
        print_row(out, 12);
        return true;
    }
    case Command::Jacobian: {
        double J[6 * VI_PANDA_DOF];
        vi_panda_jacobian(in, o.frame, J);
        print_row(J, 6 * VI_PANDA_DOF);
        return true;
    }
    case Command::Mass: {
        double M[VI_PANDA_DOF * VI_PANDA_DOF];
        vi_panda_mass_matrix(in, M);
        print_row(M, VI_PANDA_DOF * VI_PANDA_DOF);
        return true;
    }
    case Command::Lambda: {
        double L[36];
        if (vi_panda_cartesian_inertia(in, o.frame, L) != VI_OK) {
            std::fprintf(stderr, "varimp_math lambda: stdin line %ld: singular configuration\n", line_no);
            return false;
        }
        print_row(L, 36);
        return true;
    }
    case Command::Feedforward: {
        double F[6];
        if (vi_panda_task_feedforward(in, in + 7, o.frame, in + 14, in + 20, F) != VI_OK) {
            std::fprintf(stderr, "varimp_math feedforward: stdin line %ld: singular configuration\n", line_no);
            return false;
        }
        print_row(F, 6);
        return true;
    }
    case Command::Lqr: {
        const double Q[9] = {in[0], in[1], in[2], in[1], in[3], in[4], in[2], in[4], in[5]};
        double KD[18];
        const int rc = vi_lqr_gains(&table, Q, o.r, KD, KD + 9);
        if (rc != VI_OK) {
            std::fprintf(stderr, "varimp_math lqr: stdin line %ld: %s\n", line_no,
                         rc == VI_E_RANGE ? "Q is not SPD or an eigenvalue / r lies outside the table [1, 1e12]"
                                          : vi_strerror(rc));
            return false;
        }
        print_row(KD, 18);
        return true;
    }
    case Command::Gmr: {
        double cds[9];
        vi_gmr_cds(&model, in, cds, nullptr);
        print_row(cds, 9);
        return true;
    }
    case Command::GmrRaw: {
        double out[VI_GMR_OUTPUT + VI_GMR_MAX_COMPONENTS];
        vi_gmr_regress(&model, in, out);
        double cds[9];
        vi_gmr_cds(&model, in, cds, out + VI_GMR_OUTPUT);
        print_row(out, VI_GMR_OUTPUT + model.components);
        return true;
    }
    }
    return false;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc >= 2 && !std::strcmp(argv[1], "--version")) {
        std::printf("varimp_math %s\n", VARIMP_VERSION);
        return 0;
    }
    if (argc >= 2 && (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))) {
        usage(stdout);
        return 0;
    }
    Options o;
    if (argc < 2 || parse_options(argc, argv, o) != 0) {
        usage(stderr);
        return 2;
    }
    static vi_lqr_table table;  // ~32 KiB: static storage, not the stack
    if (o.command == Command::Lqr) {
        const int rc = vi_lqr_table_init(&table, o.dt_s, 1.0, 1e12, 1201);
        if (rc != VI_OK) {
            std::fprintf(stderr, "varimp_math lqr: the gain table for dt = %g s failed: %s\n", o.dt_s, vi_strerror(rc));
            return 1;
        }
    }
    static vi_gmr_model model;
    if (o.model) {
        char err[256];
        const int rc = vi_gmr_model_load(o.model, &model, err, sizeof err);
        if (rc != VI_OK) {
            std::fprintf(stderr, "varimp_math %s: %s\n", argv[1], err);
            return 1;
        }
    }
    const int n_in = o.command == Command::Lqr           ? 6
                     : o.command == Command::Feedforward ? 26
                     : o.model                           ? model.input_dim
                                                         : VI_PANDA_DOF;
    char line[4096], why[128];
    long line_no = 0;
    while (std::fgets(line, sizeof line, stdin)) {
        ++line_no;
        if (!std::strchr(line, '\n') && !std::feof(stdin)) {
            std::fprintf(stderr, "varimp_math: stdin line %ld: longer than %zu characters\n", line_no, sizeof line - 1);
            return 1;
        }
        double in[26];
        if (!parse_numbers(line, in, n_in, why, sizeof why)) {
            std::fprintf(stderr, "varimp_math %s: stdin line %ld: %s\n", argv[1], line_no, why);
            return 1;
        }
        if (!eval_row(o, table, model, in, line_no)) return 1;
    }
    return 0;
}
