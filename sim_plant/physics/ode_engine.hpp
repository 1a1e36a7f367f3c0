// The engine in ODE: one body per moving link at its centre of mass, one hinge per joint (dWorldStep, ERP 0.2,
// CFM 0). Joint angles are unwrapped, so joints whose range crosses +-pi (Panda joint 6) read continuously. The
// hinged body is an ODE body on a hinge whose velocity motor, limited to the friction torque, is the Coulomb
// friction; the grasp a ball joint, compliant through ODE's soft constraint: ERP = h k / (h k + c),
// CFM = 1 / (h k + c) at step h make it the spring-damper, integrated implicitly.
#pragma once

#include <ode/ode.h>

#include "engine.hpp"

namespace varimp {

class OdeEngine final : public PhysicsEngine {
public:
    OdeEngine() = default;
    OdeEngine(const OdeEngine &) = delete;
    OdeEngine &operator=(const OdeEngine &) = delete;
    ~OdeEngine() override;

    bool init(const ArmModel &arm, const double *q0_rad, double dt_s, double g_m_s2, const WorldSpec &world,
              std::string &error) override;
    void add_hand_wrench(const Eigen::Vector3d &f_N, const Eigen::Vector3d &at_m, const Eigen::Vector3d &t_Nm) override;
    void add_hinge_torque(double tau_Nm) override;
    void step(const double *tau_Nm) override;
    void brake(bool on, const double *tau_max_Nm) override;
    void state(double *q_rad, double *dq_rad_s) const override;
    double hinge_angle_rad() const override;
    double hinge_rate_rad_s() const override;
    Eigen::Vector3d grasp_force_on_hand_N() const override;
    double kinetic_energy_J() const override;
    double potential_energy_J() const override;

private:
    ArmModel arm_{};
    dWorldID world_ = nullptr;
    dBodyID body_[kMaxJoints] = {};
    dJointID hinge_[kMaxJoints] = {};
    dBodyID panel_ = nullptr;
    dJointID panel_hinge_ = nullptr, grasp_ = nullptr;
    dJointFeedback grasp_feedback_{};
    double q_build_[kMaxJoints] = {};  // pose at which the hinges were made (angle 0)
    double last_angle_[kMaxJoints] = {};
    double q_[kMaxJoints] = {};
    double dt_s_ = VI_CONTROL_PERIOD_S, g_ = 9.81;
    void place(const double *q_rad);
    void read_angles();
    void build_hinged_body(const WorldSpec &w);
};

}  // namespace varimp
