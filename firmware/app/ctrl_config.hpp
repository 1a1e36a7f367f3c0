// The controller's configuration (varimp_ctrl --config FILE.toml): every parameter declared once in
// ctrl_config.cpp with its default, range and unit (`varimp_ctrl --config-help` prints them); unknown or
// out-of-range keys are refused naming FILE:LINE and table.key.
#pragma once

#include <string>

namespace varimp {

enum class CtrlMode { Door, Hold, Guided, Damping };
enum class GuidedLaw { Off, Velocity, Adaptive, Ilc };
enum class GuidedBase { Admittance, Transparent };
enum class GuidedInertia { Constant, Arm };  // the order of vi_guided_inertia
enum class LawAxes { Xyz, Xy };
enum class GmrInput { Measured, Desired };
enum class DoorHinge { Estimate, Nominal };

struct CtrlConfig {
    std::string path;
    CtrlMode mode = CtrlMode::Hold;
    double deadline_us = 500.0;       // real time: a step slower than this from state in to command out is a miss
    long max_deadline_misses = 20;    // steps in a row slower than deadline_us that latch DEADLINE
    long max_invalid_states = 20;     // refused joint-state frames in a row that latch STATE_INVALID
    double stale_ms = 20.0;           // no joint state for this long after the first: fault, safe command

    // door (paper 1)
    long impedance_case = 1;          // 1 GMR + LQR, 2 GMR + scaled CDS, 3 constant CDS + LQR
    std::string model = "out/teach/model.gmr";
    double hinge_m[2] = {0.4635, 0.30}, handle_z_m = 0.4028, radius_m = 0.30;
    double target_rad = 1.0472, open_s = 6.0;
    double max_error_m = 0.05, still_speed_m_s = 0.005, reach_m = 0.01, settle_s = 0.2;
    double grasp_s = 0.5, release_s = 0.5, approach_speed_m_s = 0.05;
    double r = 1e-6, scale = 1040.37, zeta = 0.70710678118654752;
    double case3_cds[9] = {0.6, 0, 0, 0, 0.6, 0, 0, 0, 0.6};  // the constant CDS of Case 3 (3x3 row-major, SPD)
    double q_rot[3] = {1e-4, 1e-4, 1e-4};       // rotational LQR weights
    // constant part of the translational stiffness (tank; paper 1: the average along the path, set by the
    // door experiment for each case), 3x3 row-major, symmetric positive semi-definite
    double K_c_N_m[9] = {200.0, 0, 0, 0, 200.0, 0, 0, 0, 200.0};
    GmrInput gmr_input = GmrInput::Measured;    // the GMR's input: measured TCP position (paper 1) or desired
    DoorHinge hinge = DoorHinge::Nominal;       // the planner's circle: the nominal one (paper 1) or about the fitted hinge
    double estimate_arc_m = 0.03, estimate_tau_s = 0.5, max_hinge_shift_m = 0.1;
    double tank_T0_J = 1.0, tank_T_low_J = 0.2, tank_T_high_J = 5.0;

    // hold and guided: constant Cartesian impedance about the reference
    double K_trans_N_m = 2000.0, D_trans_Ns_m = 120.0, K_rot_Nm_rad = 30.0, D_rot_Nms_rad = 2.0;
    GuidedLaw law = GuidedLaw::Off;
    GuidedBase base = GuidedBase::Admittance;
    GuidedInertia inertia = GuidedInertia::Arm;
    LawAxes law_axes = LawAxes::Xyz;
    double D_transparent_Ns_m = 5.0;
    double iteration_speed_m_s = 0.01, iteration_still_s = 0.5;   // paper 2's end-of-iteration rule
    double vel_a = 500.0, vel_b = 3.0, vel_c = 50.0;             // eq. 24 (paper 2, Section V-A)
    // learning rates for the simulated Panda on the transparent base with eq. 5's M = the arm's inertia (with a
    // constant 3 kg M the adaptive law diverged at 600 for field levels 4-5; with the arm's it is stable there,
    // and 1500 nears instability at level 5: the arm's unmodelled dynamics bound the rates)
    double ad_A_f = 600.0, ad_A_d = 60.0, ad_A_c = 6.0, ad_K_e = 5.0;   // eqs. 11-12
    double ilc_A = 4.0, ilc_A_v = 0.2, ilc_A_p = 0.2, ilc_K_e = 5.0, ilc_eta = 0.02, ilc_mu = 0.02;
    double ilc_T_bar_s = 24.0, ilc_path_step_m = 4e-5, ilc_path_max_m = 1.0;  // 0 path step: time-indexed
    double M_kg = 5.0, B_Ns_m = 50.0;           // the rendered admittance (paper 2, eq. 5)
    double wrench_bound_N = 60.0;
    double wrench_timeout_ms = 100.0;           // a FtWrench frame holds this long (wall time), then zero

    // nullspace posture (all Cartesian modes): the start posture
    double k_ns_Nm_rad = 10.0, d_ns_Nms_rad = 2.0, pinv_damping = 1e-3;

    // damping (diagnostic): tau = offset - B dq
    double damping_Nms_rad = 5.0;
    double offset_Nm[7] = {0, 0, 0, 0, 0, 0, 0};
};

bool load_ctrl_config(const std::string &path, CtrlConfig &cfg, std::string &error);
// A 3x3 row-major matrix is symmetric positive semi-definite (within rounding).
bool symmetric_psd3(const double A[9]);
// The same for TOML text in memory (path names it in messages); cfg is changed only on success.
bool load_ctrl_config_text(const std::string &text, const std::string &path, CtrlConfig &cfg, std::string &error);
std::string ctrl_config_help();
std::string ctrl_config_toml(const CtrlConfig &cfg);
const char *ctrl_mode_name(CtrlMode m);

}  // namespace varimp
