// The controller's configuration (varimp_ctrl --config FILE.toml). Every parameter is declared once, in
// tools/varimp_tools/declared/ctrl_config.toml, with its TOML key, default, range, unit and meaning (the build
// generates the key table; `varimp_ctrl --config-help` prints it), and the key is bound straight to the field of
// the step's params struct that uses it (the supervisor's, the door task's, the door step's, the guided step's):
// there is no copy in between. Only what a law derives at the first joint state (the 6x6 K and D, the tank's K_c,
// the law's axes, the steps of a time) is computed from the few fields kept here. Unknown or out-of-range keys
// are refused naming FILE:LINE and table.key.
#pragma once

#include <string>

extern "C" {
#include "core/door_step.h"
#include "core/door_task.h"
#include "core/guided_step.h"
#include "core/supervisor.h"
}

namespace varimp {

// CtrlStatus.Mode's values (the DBC's table, protocol/varimp_codes.h)
enum class CtrlMode { Door = VI_MODE_DOOR, Hold = VI_MODE_HOLD, Guided = VI_MODE_GUIDED, Damping = VI_MODE_DAMPING };
enum class LawAxes { Xyz, Xy };

struct CtrlConfig {
    CtrlConfig();  // every parameter at its declared default
    std::string path;
    CtrlMode mode;
    int arm;                          // VI_ARM_*: the arm whose limits a joint state is checked against
    vi_supervisor_params supervisor;  // [controller] stale_ms, deadline_us, max_*; [guided] wrench_timeout_ms

    // [door] (paper 1)
    std::string model;         // the GMR model file
    vi_door_task_params task;  // the nominal door, the planner and its hinge estimate
    vi_door_params door;       // case, LQR and Case 2 weights, Case 3's CDS, GMR input, tank levels
    double K_c_N_m[9];         // door.K_c's translational 3x3 (its rotational part: the LQR's)
    double tank_T0_J;          // the tank's energy at start

    // [cartesian] hold and guided: constant Cartesian impedance about the reference (guided.K, guided.D)
    double K_trans_N_m, D_trans_Ns_m, K_rot_Nm_rad, D_rot_Nms_rad;
    vi_impedance_params impedance;  // nullspace posture gains (its posture: the start posture)

    // [guided] (paper 2)
    vi_guided_params guided;  // admittance, base, eq. 5's inertia, the law and its rates, bounds
    LawAxes law_axes;         // guided.law_axis

    // [damping] (diagnostic): tau = offset - B dq
    double damping_Nms_rad;
    double offset_Nm[7];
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
