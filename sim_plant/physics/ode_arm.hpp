// The arm in ODE: one body per moving link at its centre of mass, one hinge per joint, world gravity
// along -z. Torques are applied per step (the caller adds gravity compensation and friction); joint angles
// are unwrapped, so joints whose range crosses +-pi (Panda joint 6) read continuously.
#pragma once

#include <string>

#include <ode/ode.h>

#include "arm_model.hpp"

namespace varimp {

class OdeArm {
public:
    OdeArm() = default;
    OdeArm(const OdeArm &) = delete;
    OdeArm &operator=(const OdeArm &) = delete;
    ~OdeArm();

    // Builds the world at rest at q0 [rad] with step dt [s] and gravity g [m/s^2]. false + message on failure.
    bool init(const ArmModel &arm, const double *q0_rad, double dt_s, double g_m_s2, std::string &error);

    // One step with the given net joint torques [Nm].
    void step(const double *tau_Nm);

    // Brake: every hinge's velocity motor holds its joint still with up to tau_max [Nm] (stable at any
    // step, unlike an explicit -b dq torque); off releases it.
    void brake(bool on, const double *tau_max_Nm);

    void state(double *q_rad, double *dq_rad_s) const;
    double kinetic_energy_J() const;
    double potential_energy_J() const;  // sum m g z of the link COMs
    const ArmModel &arm() const { return arm_; }
    dWorldID world() const { return world_; }
    dBodyID body(int i) const { return body_[i]; }
    double dt_s() const { return dt_s_; }

private:
    ArmModel arm_{};
    dWorldID world_ = nullptr;
    dBodyID body_[kMaxJoints] = {};
    dJointID hinge_[kMaxJoints] = {};
    double q_build_[kMaxJoints] = {};  // pose at which the hinges were made (angle 0)
    double last_angle_[kMaxJoints] = {};
    double q_[kMaxJoints] = {};
    double dt_s_ = VI_CONTROL_PERIOD_S, g_ = 9.81;
    void place(const double *q_rad);
    void read_angles();
};

}  // namespace varimp
