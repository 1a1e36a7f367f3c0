#include "app/ctrl_config.hpp"

#include <cmath>
#include <vector>

#include "common/toml_keys.hpp"

namespace varimp {
namespace {

// [door]: paper 1's task, model, gains and tank
void add_door_keys(CtrlConfig &c, std::vector<Key> &k)
{
    vi_door_task_params &t = c.task;
    vi_door_params &d = c.door;
    k.push_back(integer("door", "case", &d.impedance_case, 1, 1, 3,
                        "paper 1's case: 1 GMR + LQR, 2 GMR + scaled CDS, 3 constant CDS + LQR"));
    k.push_back(choice("door", "law", &d.law, VI_DOOR_LAW_EQ25, "eq25|eq24", {"eq25", "eq24"},
                       "the impedance law: eq25 (paper 1's, v_d = 0: F = -D J dq + K e) or eq24 (the planner's v_d "
                       "in the damping and the feedforward Lambda a_d + mu v_d)"));
    k.push_back(text("door", "model", &c.model, "out/teach/model.gmr", "GMR model file (tools: make teach)"));
    k.push_back(
        real("door", "hinge_m", t.hinge_m, 2, {0.4635, 0.30}, -2.0, 2.0, "m", "nominal hinge axis (x, y) in O"));
    k.push_back(real("door", "handle_z_m", &t.handle_z_m, 1, {0.4028}, -1.0, 2.0, "m", "nominal handle height in O"));
    k.push_back(real("door", "radius_m", &t.radius_m, 1, {0.30}, 0.05, 2.0, "m", "nominal hinge to handle"));
    k.push_back(real("door", "target_rad", &t.target_rad, 1, {1.0472}, 0.05, 2.4, "rad", "opening angle"));
    k.push_back(real("door", "open_s", &t.open_s, 1, {10.0}, 0.5, 120.0, "s",
                     "planned opening time (paper 1: 10 s, from 17 to 27 s)"));
    k.push_back(real("door", "max_error_m", &t.max_error_m, 1, {0.05}, 0.005, 0.5, "m",
                     "the planner waits above this tracking error"));
    k.push_back(real("door", "still_speed_m_s", &t.still_speed_m_s, 1, {0.005}, 0.0, 0.5, "m/s",
                     "GMR frozen below this TCP speed"));
    k.push_back(
        real("door", "reach_m", &t.reach_m, 1, {0.01}, 1e-3, 0.2, "m", "at the handle / at the end: within this"));
    k.push_back(
        real("door", "settle_s", &t.settle_s, 1, {0.2}, 0.0, 10.0, "s", "approach: still at the handle this long"));
    k.push_back(real("door", "grasp_s", &t.grasp_s, 1, {0.5}, 0.0, 10.0, "s", "time to close the gripper"));
    k.push_back(real("door", "release_s", &t.release_s, 1, {0.5}, 0.0, 10.0, "s", "time to open the gripper"));
    k.push_back(real("door", "approach_speed_m_s", &t.approach_speed_m_s, 1, {0.05}, 1e-3, 1.0, "m/s",
                     "approach target speed"));
    k.push_back(real("door", "r", &d.r, 1, {1e-6}, 1e-9, 1.0, "", "LQR control weight (paper 1: 1e-6)"));
    k.push_back(real("door", "scale", &d.scale, 1, {1040.37}, 1.0, 1e5, "N/m", "Case 2: K = scale * CDS"));
    k.push_back(real("door", "zeta", &d.zeta, 1, {0.70710678118654752}, 0.1, 2.0, "", "Case 2: damping ratio"));
    k.push_back(real("door", "case3_cds", d.Q_const, 9, {0.6, 0, 0, 0, 0.6, 0, 0, 0, 0.6}, -10.0, 10.0, "",
                     "Case 3: the constant CDS (3x3 row-major, symmetric positive definite)"));
    k.push_back(real("door", "q_rot", d.q_rot, 3, {1e-4}, 1e-9, 1.0, "", "rotational LQR weights (diagonal)"));
    k.push_back(real("door", "K_c_N_m", c.K_c_N_m, 9, {200.0, 0, 0, 0, 200.0, 0, 0, 0, 200.0}, -5000.0, 5000.0, "N/m",
                     "constant part of the translational stiffness (3x3 row-major, symmetric PSD; paper 1: the path's "
                     "average stiffness); the rest is paid by the tank"));
    k.push_back(
        choice("door", "hinge", &t.estimate_hinge, 0, "nominal|estimate", {"nominal", "estimate"},
               "the planner's circle: the nominal one (paper 1's fixed circle), or about the hinge fitted to the "
               "hand's path (estimate: opens a door whose hinge sits off the nominal one to its target)"));
    k.push_back(real("door", "estimate_arc_m", &t.estimate_arc_m, 1, {0.03}, 0.005, 0.5, "m",
                     "hinge fit used once the hand is this far from the grasp"));
    k.push_back(real("door", "estimate_tau_s", &t.estimate_tau_s, 1, {0.5}, 0.01, 10.0, "s",
                     "time constant of the planner's hinge towards the fit"));
    k.push_back(real("door", "max_hinge_shift_m", &t.max_hinge_shift_m, 1, {0.1}, 0.001, 0.5, "m",
                     "fits further off the nominal hinge are ignored"));
    k.push_back(choice("door", "gmr_input", &d.gmr_desired, 0, "measured|desired", {"measured", "desired"},
                       "the GMR's input: the measured TCP position (paper 1) or the planner's desired one"));
    k.push_back(real("door", "tank_T0_J", &c.tank_T0_J, 1, {1.0}, 0.0, 100.0, "J", "tank energy at start"));
    k.push_back(
        real("door", "tank_T_low_J", &d.tank.T_low_J, 1, {0.2}, 0.0, 100.0, "J", "T_l: below it nothing is extracted"));
    k.push_back(
        real("door", "tank_T_high_J", &d.tank.T_high_J, 1, {5.0}, 0.0, 1000.0, "J", "T_u: above it nothing is stored"));
}

// [cartesian]: the constant impedance of hold and guided, and the nullspace posture of every Cartesian mode
void add_cartesian_keys(CtrlConfig &c, std::vector<Key> &k)
{
    k.push_back(real("cartesian", "K_trans_N_m", &c.K_trans_N_m, 1, {2000.0}, 0.0, 10000.0, "N/m",
                     "hold/guided translational stiffness"));
    k.push_back(real("cartesian", "D_trans_Ns_m", &c.D_trans_Ns_m, 1, {120.0}, 0.0, 1000.0, "Ns/m",
                     "hold/guided translational damping"));
    k.push_back(real("cartesian", "K_rot_Nm_rad", &c.K_rot_Nm_rad, 1, {30.0}, 0.0, 500.0, "Nm/rad",
                     "hold/guided rotational stiffness"));
    k.push_back(real("cartesian", "D_rot_Nms_rad", &c.D_rot_Nms_rad, 1, {2.0}, 0.0, 50.0, "Nms/rad",
                     "hold/guided rotational damping"));
    k.push_back(real("cartesian", "k_ns_Nm_rad", &c.impedance.k_ns_Nm_rad, 1, {10.0}, 0.0, 100.0, "Nm/rad",
                     "nullspace posture stiffness"));
    k.push_back(real("cartesian", "d_ns_Nms_rad", &c.impedance.d_ns_Nms_rad, 1, {2.0}, 0.0, 20.0, "Nms/rad",
                     "nullspace posture damping"));
    k.push_back(real("cartesian", "pinv_damping", &c.impedance.pinv_damping, 1, {1e-3}, 0.0, 1.0, "",
                     "damped pseudo-inverse lambda"));
}

// [guided]: paper 2's base, laws and bounds. The learning rates suit the simulated Panda on the transparent
// base with eq. 5's M = the arm's inertia (with a constant 3 kg M the adaptive law diverged at 600 for field
// levels 4-5; with the arm's it is stable there, and 1500 nears instability at level 5: the arm's unmodelled
// dynamics bound the rates).
void add_guided_keys(CtrlConfig &c, std::vector<Key> &k)
{
    vi_guided_params &g = c.guided;
    k.push_back(
        choice("guided", "law", &g.law, VI_LAW_OFF, "off|velocity|adaptive|ilc", {"off", "velocity", "adaptive", "ilc"},
               "paper 2's law: control off, velocity-based (eq. 24), adaptive (eqs. 11-12), iterative (eqs. 20-21)"));
    k.push_back(choice("guided", "law_axes", &c.law_axes, LawAxes::Xyz, "xyz|xy", {"xyz", "xy"},
                       "the axes of O the law acts along (xy: paper 2's planar n = 2, the human alone sets z)"));
    k.push_back(
        choice("guided", "base", &g.base, VI_BASE_ADMITTANCE, "admittance|transparent", {"admittance", "transparent"},
               "admittance: track x_r with [cartesian] K, D; transparent: only damping, the human moves the arm"));
    k.push_back(real("guided", "D_transparent_Ns_m", &g.D_transparent_Ns_m, 1, {5.0}, 0.0, 200.0, "Ns/m",
                     "transparent base: damping"));
    k.push_back(real("guided", "iteration_speed_m_s", &g.iteration_speed_m_s, 1, {0.01}, 1e-4, 0.5, "m/s",
                     "below it the hand stands still"));
    k.push_back(real("guided", "iteration_still_s", &g.iteration_still_s, 1, {0.5}, 0.01, 10.0, "s",
                     "still this long: the iteration ended"));
    k.push_back(
        real("guided", "iteration_min_s", &g.iteration_min_s, 1, {0.2}, 0.0, 10.0, "s",
             "a movement shorter than this before the still spell was no iteration (not counted, not learned)"));
    k.push_back(real_each("guided", "velocity_a_Ns_m", g.velocity.a, 3, 500.0, 0.0, 1e4, "Ns/m", "eq. 24: a"));
    k.push_back(real_each("guided", "velocity_b_s_m", g.velocity.b, 3, 3.0, 0.0, 1e3, "s/m", "eq. 24: b"));
    k.push_back(real_each("guided", "velocity_c_Ns_m", g.velocity.c, 3, 50.0, 0.0, 1e4, "Ns/m", "eq. 24: c"));
    k.push_back(
        real_each("guided", "adaptive_A_f", g.adaptive.A_f, 3, 600.0, 0.0, 1e7, "", "eq. 12: stiffness learning rate"));
    k.push_back(
        real_each("guided", "adaptive_A_d", g.adaptive.A_d, 3, 60.0, 0.0, 1e7, "", "eq. 12: damping learning rate"));
    k.push_back(
        real_each("guided", "adaptive_A_c", g.adaptive.A_c, 3, 6.0, 0.0, 1e7, "", "eq. 12: offset learning rate"));
    k.push_back(real_each("guided", "adaptive_K_e_Ns_m", g.adaptive.K_e, 3, 5.0, 0.0, 1e3, "Ns/m",
                          "eq. 11: assistive damping"));
    k.push_back(real_each("guided", "ilc_A", g.ilc.A, 3, 4.0, 0.0, 1e5, "", "eq. 21: A"));
    k.push_back(real_each("guided", "ilc_A_v", g.ilc.A_v, 3, 0.2, 0.0, 1e5, "", "eq. 21: A_v"));
    k.push_back(real_each("guided", "ilc_A_p", g.ilc.A_p, 3, 0.2, 0.0, 1e5, "", "eq. 21: A_p"));
    k.push_back(real_each("guided", "ilc_K_e_Ns_m", g.ilc.K_e, 3, 5.0, 0.0, 1e3, "Ns/m", "eq. 20: assistive damping"));
    k.push_back(real("guided", "ilc_eta_m_s", &g.ilc.eta_m_s, 1, {0.02}, 1e-6, 10.0, "m/s", "eq. 21 guard: eta"));
    k.push_back(real("guided", "ilc_mu_m_s", &g.ilc.mu_m_s, 1, {0.02}, 1e-6, 10.0, "m/s", "eq. 21 guard: mu"));
    k.push_back(
        real("guided", "ilc_T_bar_s", &g.ilc.T_bar_s, 1, {24.0}, 0.01, 600.0, "s", "longest iteration learned"));
    k.push_back(real("guided", "ilc_path_step_m", &g.ilc.path_step_m, 1, {4e-5}, 0.0, 0.1, "m",
                     "profile sample spacing along the path; 0: indexed by time (eq. 21 as written)"));
    k.push_back(real("guided", "ilc_path_max_m", &g.ilc.path_max_m, 1, {1.0}, 1e-3, 100.0, "m",
                     "longest path learned per iteration"));
    k.push_back(choice("guided", "inertia", &g.inertia, VI_INERTIA_ARM, "constant|arm", {"constant", "arm"},
                       "eq. 5's M: the arm's own translational inertia at the TCP each step, or M_kg"));
    k.push_back(real_each("guided", "M_kg", g.admittance.M_kg, 3, 5.0, 0.1, 100.0, "kg",
                          "eq. 5's mass with inertia = \"constant\""));
    k.push_back(
        real_each("guided", "B_Ns_m", g.admittance.B_Ns_m, 3, 50.0, 0.0, 1000.0, "Ns/m", "rendered damping (eq. 5)"));
    k.push_back(real("guided", "wrench_bound_N", &g.wrench_bound_N, 1, {60.0}, 1.0, 500.0, "N",
                     "a larger human force is not followed (status)"));
    k.push_back(real("guided", "wrench_timeout_ms", &c.supervisor.wrench_timeout_ms, 1, {100.0}, 1.0, 10000.0, "ms",
                     "a FtWrench frame holds this long, then the human force is taken as zero"));
    k.push_back(real("damping", "damping_Nms_rad", &c.damping_Nms_rad, 1, {5.0}, 0.0, 100.0, "Nms/rad",
                     "joints 1-4 (5-7: a fifth)"));
    k.push_back(real("damping", "offset_Nm", c.offset_Nm, 7, {0.0}, -87.0, 87.0, "Nm", "constant joint torques"));
}

std::vector<Key> keys(CtrlConfig &c)
{
    std::vector<Key> k;
    vi_supervisor_params &s = c.supervisor;
    k.push_back(
        choice("controller", "mode", &c.mode, CtrlMode::Hold, "door|hold|guided|damping",
               {"door", "hold", "guided", "damping"},
               "door (paper 1), hold (constant impedance at the start pose), guided (paper 2), damping (diagnostic)"));
    k.push_back(real("controller", "deadline_us", &s.deadline_us, 1, {500.0}, 1.0, 1000.0, "us",
                     "real time: state in to command out slower than this counts as a deadline miss"));
    k.push_back(integer("controller", "max_deadline_misses", &s.max_deadline_misses, 20, 1, 1000,
                        "real time: steps in a row slower than deadline_us that latch a fault (safe command)"));
    k.push_back(integer("controller", "max_invalid_states", &s.max_invalid_states, 20, 1, 1000,
                        "refused JointState frames (CRC, counter, length) in a row that latch a fault (safe command)"));
    k.push_back(real("controller", "stale_ms", &s.stale_ms, 1, {20.0}, 2.0, 1000.0, "ms",
                     "real time: no joint state for this long latches a fault (safe command until restart)"));
    add_door_keys(c, k);
    add_cartesian_keys(c, k);
    add_guided_keys(c, k);
    return k;
}

}  // namespace

const char *ctrl_mode_name(CtrlMode m)
{
    static const char *names[] = {"door", "hold", "guided", "damping"};
    return names[static_cast<int>(m)];
}

bool symmetric_psd3(const double A[9])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < i; ++j)
            if (std::fabs(A[3 * i + j] - A[3 * j + i]) > 1e-9 * (1.0 + std::fabs(A[3 * i + j]))) return false;
    // leading and all principal minors >= 0 (a 3x3 is PSD iff all its principal minors are)
    const double a = A[0], b = A[1], c = A[2], d = A[4], e = A[5], f = A[8],
                 tol = -1e-9 * (1.0 + a * a + d * d + f * f);
    return a >= 0 && d >= 0 && f >= 0 && a * d - b * b >= tol && a * f - c * c >= tol && d * f - e * e >= tol &&
           a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c) >=
               tol * (1.0 + std::fabs(a) + std::fabs(d) + std::fabs(f));
}

CtrlConfig::CtrlConfig() : supervisor{}, task{}, door{}, impedance{}, guided{}
{
    std::vector<Key> ks = keys(*this);
    apply_defaults(ks);
}

bool load_ctrl_config(const std::string &path, CtrlConfig &cfg, std::string &error)
{
    std::string text;
    return read_text_file(path, text, error) && load_ctrl_config_text(text, path, cfg, error);
}

bool load_ctrl_config_text(const std::string &text, const std::string &path, CtrlConfig &cfg, std::string &error)
{
    CtrlConfig c = cfg;
    c.path = path;
    std::vector<Key> ks = keys(c);
    std::vector<std::string> tables;
    if (!load_keys_text(text, path, ks, tables, error)) return false;
    if (!(c.door.tank.T_low_J < c.door.tank.T_high_J) || c.tank_T0_J < c.door.tank.T_low_J) {
        error = path + ": door.tank_T_low_J < door.tank_T0_J and door.tank_T_low_J < door.tank_T_high_J are required";
        return false;
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < i; ++j)
            if (std::fabs(c.door.Q_const[3 * i + j] - c.door.Q_const[3 * j + i]) >
                1e-9 * (1.0 + std::fabs(c.door.Q_const[3 * i + j]))) {
                error = path + ": door.case3_cds must be symmetric";
                return false;
            }
    if (!symmetric_psd3(c.K_c_N_m)) {
        error = path + ": door.K_c_N_m must be symmetric positive semi-definite";
        return false;
    }
    cfg = c;
    return true;
}

std::string ctrl_config_help()
{
    CtrlConfig c;
    return keys_help(keys(c));
}

std::string ctrl_config_toml(const CtrlConfig &cfg)
{
    CtrlConfig c = cfg;
    return keys_toml(keys(c), nullptr);
}

}  // namespace varimp
