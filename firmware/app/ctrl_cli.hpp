// varimp_ctrl's command line: the options, the configuration with the diagnostic mode on top, LCM.
#pragma once

#include <lcm/lcm.h>

#include "app/ctrl_modes.hpp"

extern "C" {
#include "core/ctrl_node.h"
#include "common/vi_args.h"
#include "common/vi_loop_stats.h"
#include "io/can_link.h"
#include "protocol/frame_auth.h"
#include "robot/panda_declared.h"
}

namespace varimp {

struct CtrlOptions {
    vi_bus_options bus{nullptr, 0,      -1.0, 0,
                       -1,      nullptr};  // --can, --lockstep, --duration-s (wall time), --rt, --spin-us, --auth-key
    const char *config_path = nullptr;
    bool check_only = false, use_lcm = true, damping_flags = false, profile = false;
    double idle_exit_s = -1.0, damping = 5.0, offset[VI_PANDA_DOF] = {0};
    long max_steps = -1;
};

// -1: go on; else the exit code (help printed, or a bad option reported)
int parse_ctrl_options(int argc, char **argv, CtrlOptions &o);
// The configuration with the command line's diagnostic mode on top: -1 to go on, else the exit code.
int configure_ctrl(const CtrlOptions &o, Controller &ctl);
// LCM for telemetry (nullptr with --no-lcm); false after reporting why it cannot open
bool open_ctrl_lcm(const CtrlOptions &o, lcm_t *&lcm);
// --auth-key: the key's context (nullptr without it); rc -1 to go on, else the exit code after saying why
vi_frame_auth *open_ctrl_auth(const CtrlOptions &o, int &rc);
// --rt, then the bus (spinning and sleeping as the clock needs): 0, or the exit code after saying why
int open_ctrl_link(const CtrlOptions &o, vi_can_link &link);
// The node's parameters: the configuration's supervisor and mode, the command line's clock and idle exit.
vi_ctrl_node_params ctrl_node_params(const CtrlOptions &o, const Controller &ctl);
// Before the first answer, with --auth-key: -1 to go on, else 1 after saying why the plant's states cannot be
// authenticated (another key, or none); 20 refused in a row first, so that the verdict is not one bad frame's.
int ctrl_auth_at_start(const vi_frame_auth &auth);
// The run summary (declared/run_summary.toml) on stdout; prof's phases and idle_s over the steps after the first.
void print_ctrl_summary(const Controller &ctl, const vi_ctrl_node &node, const vi_can_link &link,
                        const vi_loop_profile &prof, double idle_s, double wall_s, bool profiled);

}  // namespace varimp
