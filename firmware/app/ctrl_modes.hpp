// The controller's modes behind one interface: set up from the configuration (model and gain table before
// the bus opens, the rest at the first joint state), then one step per joint state that runs the mode's
// pure step function and fills the telemetry. No I/O, no clock; nothing allocates after prepare().
#pragma once

#include <cstdint>
#include <string>

#include "app/ctrl_config.hpp"
#include "varimp_telemetry_t.h"

extern "C" {
#include "core/door_step.h"
#include "core/ctrl_node.h"
#include "core/door_mode.h"
#include "core/guided_step.h"
#include "laws/gmr_model.h"
}

namespace varimp {

struct Controller {
    static constexpr int kDof = VI_PANDA_DOF;
    CtrlConfig cfg;
    vi_gmr_model gmr{};
    vi_lqr_table lqr{};
    vi_door_mode door{};  // paper 1's mode (core/door_mode.h)
    vi_guided_params guided_p{};
    vi_guided_state guided_s{};
    vi_output_chain_params damping_chain_p{};  // the diagnostic mode passes the same output chain
    vi_output_chain_state damping_chain{};
    bool ready = false;
    std::string init_error;  // why init failed, when as_mode()'s init did

    // This controller behind the node's mode interface (core/ctrl_node.h).
    vi_ctrl_mode as_mode();

    // Model file and gain table, before the bus opens (a bad model stops the start, not the first step).
    bool prepare(std::string &error);
    // The rest, at the first joint state: everything that depends on the start posture.
    bool init(const double q[kDof], std::string &error);
    // One step: torques and telemetry (mode, gains, errors, fault_bits, status_bits) from the joint state,
    // the human's force in O [N] and the faults latched outside the laws.
    void step(const double q[kDof], const double dq[kDof], const double O_f_h_N[3], uint32_t faults_in,
              double tau_Nm[kDof], varimp_telemetry_t &tm);

private:
    bool init_guided(const double q[kDof], const vi_impedance_params &ip, std::string &error);
    void step_door(const double q[kDof], const double dq[kDof], uint32_t faults_in, double tau_Nm[kDof],
                   varimp_telemetry_t &tm);
    void step_guided(const double q[kDof], const double dq[kDof], const double O_f_h_N[3], uint32_t faults_in,
                     double tau_Nm[kDof], varimp_telemetry_t &tm);
    void step_damping(const double q[kDof], const double dq[kDof], uint32_t faults_in, double tau_Nm[kDof],
                      varimp_telemetry_t &tm);
};

}  // namespace varimp
