#include "plant_body.hpp"

#include <cstring>

#include "joint_friction.hpp"
#include "plant_loop.hpp"

namespace varimp {

bool PlantBody::init(bool practice, std::string &error)
{
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm, scene.q0_rad, T, tcp);
    WorldSpec bodies;
    if (!world.plan(scene, tcp.translation(), bodies, error)) return false;
    sim = make_engine(engine_kind, error);
    if (!sim || !sim->init(arm, scene.q0_rad, dt_s, 9.81, bodies, error)) return false;
    world.attach(*sim);
    if (practice && scene.human.source != HumanSource::Model) {
        error = "--practice-out needs the operator model (scene human.source = \"model\")";
        return false;
    }
    if (practice) world.start_practice();
    return true;
}

void PlantBody::sense(long k, double wall_s, Sensed &s)
{
    sim->state(s.q, s.dq);
    s.gt = varimp_ground_truth_t{};
    arm_fk(arm, s.q, s.T_joint, s.T_tcp);
    tcp_state(arm, s.T_joint, s.T_tcp, s.dq, s.gt);
    s.wr = world.evaluate(static_cast<double>(k) * dt_s, Eigen::Vector3d(s.gt.O_p_TCP_m), Eigen::Vector3d(s.gt.O_v_TCP),
                          wall_s);
    s.js = vi_joint_state_msg{};
    const size_t n = sizeof(double) * static_cast<size_t>(arm.dof);
    std::memcpy(s.js.Q, s.q, n);
    std::memcpy(s.js.Qd, s.dq, n);
    std::memcpy(s.js.TauJ, tau_applied_Nm, n);
    s.js.Step = static_cast<double>(k);
}

void PlantBody::command(const Sensed &s, const double *tau_motor, bool held)
{
    sim->brake(held, arm.tau_max_Nm);
    double g[kMaxJoints] = {0};
    if (scene.gravity_compensation) arm_gravity_at(arm, s.T_joint, 9.81, g);
    joint_friction(scene.friction, arm.dof, s.dq, tau_friction_Nm);
    for (int i = 0; i < arm.dof; ++i) {
        tau_motor_Nm[i] = tau_motor[i];
        tau_applied_Nm[i] = tau_motor[i] + g[i];
    }
}

void PlantBody::step(long k, const Sensed &s)
{
    world.apply(s.wr, Eigen::Vector3d(s.gt.O_p_TCP_m), static_cast<double>(k) * dt_s);
    double tau_net[kMaxJoints];
    for (int i = 0; i < arm.dof; ++i) tau_net[i] = tau_applied_Nm[i] + tau_friction_Nm[i];
    sim->step(tau_net);
}

void PlantBody::human_impedance(PlantReport &r) const
{
    r.human_model = scene.human.source == HumanSource::Model;
    for (int j = 0; j < 3; ++j) {
        r.human_K_N_m[j] = world.human().stiffness_N_m()[j];
        r.human_K_v_Ns_m[j] = world.human().viscosity_Ns_m()[j];
    }
}

}  // namespace varimp
