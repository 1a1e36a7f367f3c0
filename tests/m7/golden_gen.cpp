// Host side of the Cortex-M7 check: loads the door case's controller config, its GMR model and the
// paper-2 configs exactly as varimp_ctrl does, replays the recorded closed-loop inputs through the core
// (tests/m7/golden_sets.c) and writes what the target needs as C: the parameter structs (an MCU has no
// file system: this is how a model reaches it), the inputs and the host's outputs (hex floats: exact).
//   golden_gen DOOR_CONFIG GUIDED_CONFIG_DIR DOOR_STEPS GUIDED_STEPS OUT_DIR   (steps: decompressed recordings)
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/ctrl_config.hpp"
#include "app/ctrl_modes.hpp"

extern "C" {
#include "common/vi_error.h"
#include "golden_sets.h"
#include "laws/gmr_model.h"
}

namespace {

using varimp::CtrlConfig;

[[noreturn]] void die(const std::string &what)
{
    std::fprintf(stderr, "golden_gen: %s\n", what.c_str());
    std::exit(1);
}

// a recording (tests/m7/record_trajectory.py): per line the counts' differences from the previous line
std::vector<std::vector<int32_t>> read_steps(const std::string &path, size_t width)
{
    std::ifstream f(path);
    if (!f) die(path + ": cannot open");
    std::vector<std::vector<int32_t>> rows;
    std::vector<int64_t> acc(width, 0);
    std::string line;
    for (int n = 1; std::getline(f, line); ++n) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream in(line);
        std::vector<int32_t> row(width);
        for (size_t i = 0; i < width; ++i) {
            int64_t d;
            if (!(in >> d)) die(path + ":" + std::to_string(n) + ": fewer than " + std::to_string(width) + " counts");
            acc[i] += d;
            row[i] = static_cast<int32_t>(acc[i]);
        }
        rows.push_back(row);
    }
    if (rows.empty()) die(path + ": no steps");
    return rows;
}

CtrlConfig load(const std::string &path)
{
    CtrlConfig cfg;
    std::string error;
    if (!varimp::load_ctrl_config(path, cfg, error)) die(error);
    return cfg;
}

// C source writer: designated initializers, doubles as hex floats
struct Out {
    std::string s;
    void raw(const std::string &t) { s += t; }
    void num(double x)
    {
        char b[40];
        std::snprintf(b, sizeof b, "%a", x);
        s += b;
    }
    void f(const char *name, double x) { s += std::string(".") + name + " = ", num(x), s += ", "; }
    void i(const char *name, long long x) { s += std::string(".") + name + " = " + std::to_string(x) + ", "; }
    void a(const char *name, const double *x, int n)
    {
        s += std::string(".") + name + " = {";
        for (int k = 0; k < n; ++k) num(x[k]), s += k + 1 < n ? ", " : "";
        s += "}, ";
    }
    void list(const double *x, int n)
    {
        s += "{";
        for (int k = 0; k < n; ++k) num(x[k]), s += k + 1 < n ? ", " : "";
        s += "}, ";
    }
    void open(const char *name) { s += std::string(".") + name + " = {"; }
    void close() { s += "}, "; }
};

void put(Out &o, const vi_impedance_params &p)
{
    o.f("k_ns_Nm_rad", p.k_ns_Nm_rad), o.f("d_ns_Nms_rad", p.d_ns_Nms_rad), o.a("q_ns_rad", p.q_ns_rad, 7);
    o.f("pinv_damping", p.pinv_damping);
}

void put(Out &o, const vi_output_chain_params &p)
{
    o.a("tau_max_Nm", p.tau_max_Nm, 7), o.f("rate_max_Nm_s", p.rate_max_Nm_s), o.f("dt_s", p.dt_s);
}

void put(Out &o, const vi_door_mode_config &c)
{
    const vi_door_params &d = c.door;
    o.open("door");
    o.i("impedance_case", d.impedance_case), o.i("gmr_desired", d.gmr_desired), o.f("r", d.r), o.f("scale", d.scale);
    o.f("zeta", d.zeta), o.a("Q_const", d.Q_const, 9), o.a("q_rot", d.q_rot, 3), o.a("K_c", d.K_c, 36);
    o.open("impedance"), put(o, d.impedance), o.close();
    o.open("tank"), o.f("T_low_J", d.tank.T_low_J), o.f("T_high_J", d.tank.T_high_J), o.f("dt_s", d.tank.dt_s),
        o.close();
    o.open("chain"), put(o, d.chain), o.close();
    o.close();
    const vi_door_task_params &t = c.task;
    o.open("task");
    o.a("hinge_m", t.hinge_m, 2), o.f("handle_z_m", t.handle_z_m), o.f("radius_m", t.radius_m),
        o.f("target_rad", t.target_rad);
    o.f("open_s", t.open_s), o.f("max_error_m", t.max_error_m), o.f("still_speed_m_s", t.still_speed_m_s),
        o.f("reach_m", t.reach_m);
    o.f("settle_s", t.settle_s), o.f("grasp_s", t.grasp_s), o.f("release_s", t.release_s),
        o.f("approach_speed_m_s", t.approach_speed_m_s);
    o.f("dt_s", t.dt_s), o.i("estimate_hinge", t.estimate_hinge), o.f("estimate_arc_m", t.estimate_arc_m);
    o.f("estimate_tau_s", t.estimate_tau_s), o.f("max_hinge_shift_m", t.max_hinge_shift_m);
    o.close();
    o.a("K_c_N_m", c.K_c_N_m, 9), o.f("tank_T0_J", c.tank_T0_J);
    o.open("impedance"), put(o, c.impedance), o.close();
    o.f("dt_s", c.dt_s);
}

void put(Out &o, const vi_guided_params &p)
{
    o.open("admittance"), o.a("M_kg", p.admittance.M_kg, 3), o.a("B_Ns_m", p.admittance.B_Ns_m, 3),
        o.f("dt_s", p.admittance.dt_s), o.close();
    o.a("K", p.K, 36), o.a("D", p.D, 36), o.f("D_transparent_Ns_m", p.D_transparent_Ns_m);
    o.i("base", p.base), o.i("inertia", p.inertia), o.i("law", p.law);
    o.raw(".law_axis = {" + std::to_string(p.law_axis[0]) + ", " + std::to_string(p.law_axis[1]) + ", " +
          std::to_string(p.law_axis[2]) + "}, ");
    o.open("velocity"), o.a("a", p.velocity.a, 3), o.a("b", p.velocity.b, 3), o.a("c", p.velocity.c, 3), o.close();
    o.open("adaptive"), o.a("A_f", p.adaptive.A_f, 3), o.a("A_d", p.adaptive.A_d, 3), o.a("A_c", p.adaptive.A_c, 3);
    o.a("K_e", p.adaptive.K_e, 3), o.f("dt_s", p.adaptive.dt_s), o.close();
    const vi_ilc_params &l = p.ilc;
    o.open("ilc"), o.a("A", l.A, 3), o.a("A_v", l.A_v, 3), o.a("A_p", l.A_p, 3), o.a("K_e", l.K_e, 3),
        o.f("eta_m_s", l.eta_m_s);
    o.f("mu_m_s", l.mu_m_s), o.f("T_bar_s", l.T_bar_s), o.f("dt_s", l.dt_s), o.f("path_step_m", l.path_step_m);
    o.f("path_max_m", l.path_max_m), o.i("hold_steps", static_cast<long long>(l.hold_steps)), o.close();
    o.f("iteration_speed_m_s", p.iteration_speed_m_s), o.f("iteration_still_s", p.iteration_still_s);
    o.f("wrench_bound_N", p.wrench_bound_N);
    o.open("impedance"), put(o, p.impedance), o.close();
    o.open("chain"), put(o, p.chain), o.close();
}

void put(Out &o, const vi_gmr_params &p)
{
    o.i("components", p.components), o.i("input_dim", p.input_dim), o.a("weight", p.weight, p.components);
    o.open("mean");
    for (int k = 0; k < p.components; ++k) o.list(p.mean[k], VI_GMR_MAX_JOINT);
    o.close();
    o.open("cov");
    for (int k = 0; k < p.components; ++k) o.list(p.cov[k], VI_GMR_MAX_JOINT * VI_GMR_MAX_JOINT);
    o.close();
    o.f("l_diag_min", p.l_diag_min), o.f("cond_max", p.cond_max), o.f("eig_max", p.eig_max);
}

void table(Out &o, const char *decl, const std::vector<double> &v, size_t width)
{
    o.raw(std::string(decl) + " = {\n");
    for (size_t k = 0; k < v.size(); ++k) o.num(v[k]), o.raw((k + 1) % width ? ", " : ",\n");
    o.raw("};\n");
}

void itable(Out &o, const char *decl, const std::vector<std::vector<int32_t>> &rows)
{
    o.raw(std::string(decl) + " = {\n");
    for (const auto &r : rows) {
        o.raw("{");
        for (int32_t c : r) o.raw(std::to_string(c) + ", ");
        o.raw("},\n");
    }
    o.raw("};\n");
}

// a deterministic generator for the unit sets' inputs (splitmix64)
double uniform(uint64_t &state, double lo, double hi)
{
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return lo + (hi - lo) * static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1p-53;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc != 6) die("usage: golden_gen DOOR_CONFIG GUIDED_CONFIG_DIR DOOR_STEPS GUIDED_STEPS OUT_DIR");
    const std::string door_path = argv[1], guided_dir = argv[2], out_dir = argv[5];
    CtrlConfig door_cfg = load(door_path);
    std::string model = door_cfg.model;
    if (!model.empty() && model[0] != '/') model = door_path.substr(0, door_path.find_last_of('/') + 1) + model;
    static vi_gmr_model gmr;
    static vi_gmr_params gmr_p;
    char err[512];
    if (vi_gmr_model_load_params(model.c_str(), &gmr, &gmr_p, err, sizeof err) != VI_OK) die(err);
    static vi_lqr_table lqr;
    if (golden_lqr_table(&lqr) != VI_OK) die("the LQR table failed its checks");
    const auto door_steps = read_steps(argv[3], GOLDEN_DOOR_IN), guided_steps = read_steps(argv[4], GOLDEN_GUIDED_IN);

    // the door mode as varimp_ctrl sets it up (ctrl_modes.cpp), replayed over the recording
    vi_door_mode_config dc{};
    dc.door = door_cfg.door, dc.task = door_cfg.task, dc.tank_T0_J = door_cfg.tank_T0_J,
    dc.impedance = door_cfg.impedance;
    std::memcpy(dc.K_c_N_m, door_cfg.K_c_N_m, sizeof dc.K_c_N_m);
    dc.dt_s = 1e-3;
    static vi_door_mode door;
    double q0[7], dq0[7];
    golden_joint_state(door_steps[0].data(), q0, dq0);
    const char *why = "";
    if (vi_door_mode_init(&door, &dc, &gmr, &lqr, q0, &why) != VI_OK) die(why);
    std::vector<double> door_out, imp_in, imp_out, gmr_in, gmr_out, lqr_in, lqr_out;
    const size_t every = door_steps.size() / 64;
    for (size_t k = 0; k < door_steps.size(); ++k) {
        double y[GOLDEN_DOOR_OUT];
        golden_door_step(&door, door_steps[k].data(), y);
        door_out.insert(door_out.end(), y, y + GOLDEN_DOOR_OUT);
        if (k % every == every / 2 && gmr_in.size() < 64 * 3) {  // unit sets on the run's own inputs
            double q[7], dq[7];
            golden_joint_state(door_steps[k].data(), q, dq);
            const vi_door_task_output &t = door.task;
            const double *parts[] = {q, dq, t.O_p_d_m, t.O_R_d, t.O_v_d, door.out.K, door.out.D};
            const int sizes[] = {7, 7, 3, 9, 6, 36, 36};
            for (int i = 0; i < 7; ++i) imp_in.insert(imp_in.end(), parts[i], parts[i] + sizes[i]);
            gmr_in.insert(gmr_in.end(), door.out.impedance.O_p_m, door.out.impedance.O_p_m + 3);
            double cds[9];
            golden_gmr(&gmr, door.out.impedance.O_p_m, cds);
            for (int i = 0; i < 9; ++i)
                cds[i] *= door.door_p.scale * door.door_p.r;  // a Q the table covers (Q / r <= 1e12)
            lqr_in.insert(lqr_in.end(), cds, cds + 9);
        }
    }
    const size_t n_unit = gmr_in.size() / 3;
    for (size_t k = 0; k < n_unit; ++k) {
        double y[GOLDEN_LQR_OUT > GOLDEN_IMP_OUT ? GOLDEN_LQR_OUT : GOLDEN_IMP_OUT];
        golden_gmr(&gmr, &gmr_in[3 * k], y), gmr_out.insert(gmr_out.end(), y, y + GOLDEN_GMR_OUT);
        golden_lqr(&lqr, &lqr_in[9 * k], y), lqr_out.insert(lqr_out.end(), y, y + GOLDEN_LQR_OUT);
        golden_impedance(&door.door_p.impedance, &imp_in[GOLDEN_IMP_IN * k], y),
            imp_out.insert(imp_out.end(), y, y + GOLDEN_IMP_OUT);
    }
    std::vector<double> fk_in, fk_out, lqr_table(lqr.log_k, lqr.log_k + lqr.n);
    lqr_table.insert(lqr_table.end(), lqr.log_d, lqr.log_d + lqr.n);
    uint64_t rng = 1;
    const double q_lo[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
    const double q_hi[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
    std::vector<double> libm_in, libm_out;
    for (int k = 0; k < 4096; ++k) {  // angles over a turn, exponents and magnitudes as the laws meet them
        const double ab[2] = {uniform(rng, -M_PI, M_PI), uniform(rng, -30.0, 5.0)};
        double y[GOLDEN_LIBM_OUT];
        golden_libm(ab, y);
        libm_in.insert(libm_in.end(), ab, ab + 2), libm_out.insert(libm_out.end(), y, y + GOLDEN_LIBM_OUT);
    }
    for (int k = 0; k < 64; ++k) {
        double q[7], y[GOLDEN_FK_OUT];
        for (int i = 0; i < 7; ++i) q[i] = uniform(rng, q_lo[i], q_hi[i]);
        golden_fk(q, y);
        fk_in.insert(fk_in.end(), q, q + 7), fk_out.insert(fk_out.end(), y, y + GOLDEN_FK_OUT);
    }

    // paper 2's laws through the guided mode as varimp_ctrl sets it up, over the recorded guided run
    const char *laws[3] = {"velocity", "adaptive", "ilc"};
    const char *config_of[3] = {"field_nonrep_velocity", "field_nonrep_adaptive", "field_rep_ilc"};  // configs/paper2/
    vi_guided_params gp[3];
    std::vector<double> guided_out;
    static vi_guided_gains profile[GOLDEN_ILC_SAMPLES];
    static vi_ilc_term ring[GOLDEN_ILC_HOLD];
    const vi_ilc_storage mem = {profile, GOLDEN_ILC_SAMPLES, ring, GOLDEN_ILC_HOLD};
    golden_joint_state(guided_steps[0].data(), q0, dq0);
    for (int l = 0; l < 3; ++l) {
        static varimp::Controller ctl;
        ctl = varimp::Controller{};
        ctl.cfg = load(guided_dir + "/" + config_of[l] + ".toml");
        std::string error;
        if (!ctl.prepare(error) || !ctl.init(q0, error)) die(std::string(laws[l]) + ": " + error);
        gp[l] = ctl.guided_p;
        vi_guided_free(&ctl.guided_s);
        // the profile is 168 B a sample: the config's 1 m at 40 um (25001 samples, 4.2 MB) is more RAM than an
        // MCU has; 0.2 m (5001 samples) covers the recorded run's path and fits beside everything else
        gp[l].ilc.path_max_m = 0.2;
        if (gp[l].law == VI_LAW_ILC &&
            (vi_ilc_samples(&gp[l].ilc) > GOLDEN_ILC_SAMPLES || gp[l].ilc.hold_steps > GOLDEN_ILC_HOLD))
            die("the ILC needs more storage than GOLDEN_ILC_SAMPLES / GOLDEN_ILC_HOLD");
        static vi_guided_state s;
        if (vi_guided_init_in(&s, &gp[l], q0, &mem) != VI_OK) die(std::string(laws[l]) + ": vi_guided_init_in failed");
        for (const auto &row : guided_steps) {
            double y[GOLDEN_GUIDED_OUT];
            golden_guided_step(&s, &gp[l], row.data(), y);
            guided_out.insert(guided_out.end(), y, y + GOLDEN_GUIDED_OUT);
        }
    }

    // each law alone over a sequence of synthetic inputs (seeded): the tank with the door's levels and a
    // varying stiffness that both takes and gives energy, the chain past its limits, paper 2's laws
    std::vector<double> tank_in, tank_out, chain_in, chain_out, vel_in, vel_out, learn_in, adaptive_out, ilc_out;
    {
        vi_tank_state ts;
        vi_tank_init(&ts, &door.door_p.tank, dc.tank_T0_J);
        vi_output_chain_params cp;
        vi_output_chain_panda(&cp, 1e-3);
        vi_output_chain_state cs;
        vi_output_chain_init(&cs);
        vi_guided_gains as;
        vi_adaptive_init(&as, nullptr);
        static vi_ilc_state is;
        if (vi_ilc_init_in(&is, &gp[2].ilc, &mem) != VI_OK) die("ilc: vi_ilc_init_in failed");
        for (int k = 0; k < GOLDEN_LAW_STEPS; ++k) {
            double t[GOLDEN_TANK_IN] = {0}, y[GOLDEN_TANK_OUT > 7 ? GOLDEN_TANK_OUT : 7];
            for (int i = 0; i < 6; ++i)
                t[i] = uniform(rng, -0.05, 0.05), t[6 + i] = uniform(rng, -0.01, 0.01), t[12 + 7 * i] = 50.0;
            for (int i = 0; i < 3; ++i)
                for (int j = i; j < 3; ++j) t[48 + 6 * i + j] = t[48 + 6 * j + i] = uniform(rng, -200.0, 200.0);
            golden_tank(&ts, &door.door_p.tank, t, y);
            tank_in.insert(tank_in.end(), t, t + GOLDEN_TANK_IN),
                tank_out.insert(tank_out.end(), y, y + GOLDEN_TANK_OUT);
            double c7[7];
            for (int i = 0; i < 7; ++i) c7[i] = uniform(rng, -100.0, 100.0);
            golden_chain(&cs, &cp, c7, y);
            chain_in.insert(chain_in.end(), c7, c7 + 7), chain_out.insert(chain_out.end(), y, y + 7);
            double v3[3] = {uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3)};
            golden_velocity(&gp[0].velocity, v3, y);
            vel_in.insert(vel_in.end(), v3, v3 + 3), vel_out.insert(vel_out.end(), y, y + 3);
            double l[GOLDEN_LEARN_IN];
            for (int i = 0; i < 3; ++i) {
                const double x = 0.1 * std::sin(1e-3 * k + i), dx = 0.1 * std::cos(1e-3 * k + i);
                l[i] = x, l[3 + i] = dx, l[6 + i] = x + uniform(rng, -0.005, 0.005),
                l[9 + i] = dx + uniform(rng, -0.02, 0.02);
            }
            learn_in.insert(learn_in.end(), l, l + GOLDEN_LEARN_IN);
            golden_adaptive(&as, &gp[1].adaptive, l, y),
                adaptive_out.insert(adaptive_out.end(), y, y + GOLDEN_LEARN_OUT);
            golden_ilc(&is, &gp[2].ilc, l, y), ilc_out.insert(ilc_out.end(), y, y + GOLDEN_LEARN_OUT);
        }
    }

    Out h, c;
    h.raw("/* generated by tests/m7/golden_gen.cpp from " + door_path +
          ": do not edit */\n#pragma once\n"
          "#include \"golden_sets.h\"\n");
    h.raw("enum { GOLDEN_LIBM_N = 4096, GOLDEN_UNIT_N = " + std::to_string(n_unit) +
          ", GOLDEN_FK_N = 64, GOLDEN_LQR_POINTS = " + std::to_string(lqr.n) +
          ", GOLDEN_DOOR_STEPS = " + std::to_string(door_steps.size()) +
          ", GOLDEN_GUIDED_STEPS = " + std::to_string(guided_steps.size()) + " };\n");
    h.raw("extern const vi_gmr_params golden_gmr_params;\nextern const vi_door_mode_config golden_door_config;\n"
          "extern const vi_guided_params golden_guided_params[3];\nextern const vi_impedance_params "
          "golden_impedance_params;\n"
          "extern const double golden_tank_in[], golden_tank_out[], golden_chain_in[], golden_chain_out[], "
          "golden_vel_in[],\n"
          "    golden_vel_out[], golden_learn_in[], golden_adaptive_out[], golden_ilc_out[];\n"
          "extern const double golden_libm_in[], golden_libm_out[], golden_fk_in[], golden_fk_out[], golden_gmr_in[], "
          "golden_gmr_out[], golden_lqr_table_out[],\n"
          "    golden_lqr_in[], golden_lqr_out[], golden_imp_in[], golden_imp_out[], golden_door_out[], "
          "golden_guided_out[];\n"
          "extern const int32_t golden_door_in[][GOLDEN_DOOR_IN], golden_guided_in[][GOLDEN_GUIDED_IN];\n");
    c.raw("/* generated by tests/m7/golden_gen.cpp: do not edit */\n#include \"golden_data.h\"\n");
    c.raw("const vi_gmr_params golden_gmr_params = {"), put(c, gmr_p), c.raw("};\n");
    c.raw("const vi_door_mode_config golden_door_config = {"), put(c, dc), c.raw("};\n");
    c.raw("const vi_guided_params golden_guided_params[3] = {");
    for (auto &p : gp) c.raw("{"), put(c, p), c.raw("}, ");
    c.raw("};\n");
    c.raw("const vi_impedance_params golden_impedance_params = {"), put(c, door.door_p.impedance), c.raw("};\n");
    table(c, "const double golden_tank_in[]", tank_in, 12),
        table(c, "const double golden_tank_out[]", tank_out, GOLDEN_TANK_OUT);
    table(c, "const double golden_chain_in[]", chain_in, 7), table(c, "const double golden_chain_out[]", chain_out, 7);
    table(c, "const double golden_vel_in[]", vel_in, 3), table(c, "const double golden_vel_out[]", vel_out, 3);
    table(c, "const double golden_learn_in[]", learn_in, GOLDEN_LEARN_IN);
    table(c, "const double golden_adaptive_out[]", adaptive_out, 6),
        table(c, "const double golden_ilc_out[]", ilc_out, 6);
    table(c, "const double golden_libm_in[]", libm_in, 2),
        table(c, "const double golden_libm_out[]", libm_out, GOLDEN_LIBM_OUT);
    table(c, "const double golden_fk_in[]", fk_in, 7), table(c, "const double golden_fk_out[]", fk_out, GOLDEN_FK_OUT);
    table(c, "const double golden_gmr_in[]", gmr_in, 3), table(c, "const double golden_gmr_out[]", gmr_out, 9);
    table(c, "const double golden_lqr_table_out[]", lqr_table, 8);
    table(c, "const double golden_lqr_in[]", lqr_in, 9),
        table(c, "const double golden_lqr_out[]", lqr_out, GOLDEN_LQR_OUT);
    table(c, "const double golden_imp_in[]", imp_in, GOLDEN_IMP_IN),
        table(c, "const double golden_imp_out[]", imp_out, GOLDEN_IMP_OUT);
    itable(c, "const int32_t golden_door_in[][GOLDEN_DOOR_IN]", door_steps);
    table(c, "const double golden_door_out[]", door_out, GOLDEN_DOOR_OUT);
    itable(c, "const int32_t golden_guided_in[][GOLDEN_GUIDED_IN]", guided_steps);
    table(c, "const double golden_guided_out[]", guided_out, GOLDEN_GUIDED_OUT);
    for (auto [name, o] : {std::pair<const char *, Out *>{"golden_data.h", &h}, {"golden_data.c", &c}}) {
        const std::string path = out_dir + "/" + name, tmp = path + ".tmp";
        std::ofstream f(tmp);
        f << o->s;
        if (!f.good()) die(path + ": cannot write");
        f.close();
        if (std::rename(tmp.c_str(), path.c_str()) != 0) die(path + ": cannot write");
    }
    std::printf("golden_gen: %zu door steps, %zu guided steps x 3 laws, %zu unit vectors -> %s\n", door_steps.size(),
                guided_steps.size(), n_unit, out_dir.c_str());
    return 0;
}
