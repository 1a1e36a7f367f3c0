// The physics engine behind the plant: what the scene logic needs of one (varimp_plant --engine ode|mujoco). The
// arm of arm_model.hpp on hinges (no joint limits, no damping: friction comes in as torques), world gravity along
// -z, and at most one scene body: a rigid body on a hinge to the world (the door panel) with Coulomb friction and
// stops, held by the hand at a grasp point (rigid, or an isotropic spring-damper F = -k d - c d'). Everything else
// of a scene (the door's spring and intervention, the human, the fields, the surface contact) is a wrench the
// scene computes and puts on the hand or a torque on the hinge, the same on every engine.
//
// A step: add_hand_wrench / add_hinge_torque for this step, then step(tau): the wrenches and the joint torques
// act over one step of dt and are then cleared.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "arm_model.hpp"

namespace varimp {

enum class EngineKind { Ode, Mujoco };

// A body on a hinge to the world, built at rest at hinge angle 0 (all in O).
struct HingedBody {
    Eigen::Vector3d hinge_m = Eigen::Vector3d::Zero();           // a point on the hinge axis
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();             // unit axis: a positive angle turns about it
    Eigen::Vector3d com_m = Eigen::Vector3d::Zero();             // centre of mass at angle 0
    double mass_kg = 1.0;                                        //
    Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Identity();  // about the centre of mass, O axes at angle 0
    double friction_Nm = 0.0;                                    // hinge Coulomb friction (a torque-limited hold)
    double lo_rad = -1.0, hi_rad = 1.0;                          // stops
};

// The hand (the arm's last link) on the hinged body at point_m (where both are at the start).
struct GraspSpec {
    Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
    bool compliant = true;     // false: a rigid ball joint
    double stiffness_N_m = 0;  // compliant: F = -k d - c d', d = hand point - body point
    double damping_Ns_m = 0;
};

// What the engine builds besides the arm.
struct WorldSpec {
    bool hinged_body = false;
    HingedBody body;
    bool grasped = false;  // the hand holds the hinged body
    GraspSpec grasp;
};

class PhysicsEngine {
public:
    virtual ~PhysicsEngine() = default;
    // The arm at rest at q0 [rad], step dt [s], gravity g [m/s^2], and the world's bodies. false + message.
    virtual bool init(const ArmModel &arm, const double *q0_rad, double dt_s, double g_m_s2, const WorldSpec &world,
                      std::string &error) = 0;
    // For this step: a wrench on the hand (force [N] at point at_m, torque [Nm], O frame) and a torque on the hinge.
    virtual void add_hand_wrench(const Eigen::Vector3d &f_N, const Eigen::Vector3d &at_m,
                                 const Eigen::Vector3d &t_Nm) = 0;
    virtual void add_hinge_torque(double tau_Nm) = 0;
    // One step with the given net joint torques [Nm].
    virtual void step(const double *tau_Nm) = 0;
    // Brake: every joint held still by a dry friction of up to tau_max [Nm] (stable at any step, unlike an
    // explicit -b dq torque); off releases it.
    virtual void brake(bool on, const double *tau_max_Nm) = 0;
    // Joint angles (continuous through +-pi) and rates; NaN after the engine has diverged.
    virtual void state(double *q_rad, double *dq_rad_s) const = 0;
    virtual double hinge_angle_rad() const = 0;
    virtual double hinge_rate_rad_s() const = 0;
    // The force the grasp exerted on the hand during the last step [N, O frame].
    virtual Eigen::Vector3d grasp_force_on_hand_N() const = 0;
    virtual double kinetic_energy_J() const = 0;    // the arm's links
    virtual double potential_energy_J() const = 0;  // sum m g z of the arm's link COMs
    // The world in the engine's own model format, to load it in the engine's tools ("" if it has none).
    virtual std::string model_xml() const { return ""; }
};

// The step every engine takes: (0, 0.01] s; false + message otherwise.
bool engine_step_ok(double dt_s, std::string &error);
// ode or mujoco (nullptr + message if this build has no such engine).
std::unique_ptr<PhysicsEngine> make_engine(EngineKind kind, std::string &error);
// "ode" | "mujoco" -> kind; false for any other name.
bool parse_engine(const std::string &name, EngineKind &kind);
const char *engine_name(EngineKind kind);
// Whether this build has the MuJoCo engine (the build says why not when it has not).
bool have_mujoco();

}  // namespace varimp
