// The engine in MuJoCo (its C API, from the pinned PyPI wheel: tools/requirements.txt). The model is written as
// MJCF from the same ArmModel the ODE engine builds (urdfdom's reading of the URDF, fixed links merged), so both
// engines step the same masses and inertias: one body per moving link with its inertial, one hinge per joint, no
// geoms, no limits, semi-implicit Euler. The hinged body is a body on a limited hinge whose frictionloss is the
// Coulomb friction; the brake the arm's joints' frictionloss. The rigid grasp is a site-based connect equality;
// the compliant one the spring-damper itself, applied as a pair of forces each step: MuJoCo's soft constraints
// are mass-normalised (no N/m), and the explicit spring is stable where h^2 k / m + 2 h c / m < 4 for the least
// effective mass m at the grasp (init checks it with a margin of 2 and names the keys).
// A step is mj_step1 (done at the end of the step before), the wrenches into qfrc_applied, mj_step2, mj_step1:
// the forces of a step act at that step's kinematics, and the state read between steps is the kinematics' own.
#pragma once

#include "engine.hpp"

struct mjModel_;
struct mjData_;

namespace varimp {

class MujocoEngine final : public PhysicsEngine {
public:
    MujocoEngine() = default;
    MujocoEngine(const MujocoEngine &) = delete;
    MujocoEngine &operator=(const MujocoEngine &) = delete;
    ~MujocoEngine() override;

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

    // The MJCF the engine compiled (varimp_plant --engine-xml: to load the same world in MuJoCo's own tools).
    std::string model_xml() const override { return mjcf_; }

private:
    ArmModel arm_{};
    mjModel_ *m_ = nullptr;
    mjData_ *d_ = nullptr;
    std::string mjcf_;
    WorldSpec world_{};
    int hand_body_ = -1, panel_dof_ = -1, panel_qpos_ = -1, hand_site_ = -1, panel_site_ = -1;
    bool diverged_ = false;
    Eigen::Vector3d grasp_force_N_ = Eigen::Vector3d::Zero();
    bool check_grasp_step(double dt_s, std::string &error);
    void spring_grasp();
    void read_connect_force();
};

}  // namespace varimp
