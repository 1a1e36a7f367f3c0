// The simulated Panda's body and its world for one step of the plant process: the arm in its physics engine
// (ODE or MuJoCo) and the scene (sense: the state, kinematics and the scene's wrenches; act: the guard's torque
// on top of gravity compensation and friction, then one engine step). No bus, no clock: wall times come in as
// arguments.
#pragma once

#include <memory>
#include <string>

#include "arm_model.hpp"
#include "engine.hpp"
#include "plant_io.hpp"
#include "scene.hpp"
#include "scene_world.hpp"

namespace varimp {

struct PlantReport;

struct PlantBody {
    const ArmModel &arm;
    const Scene &scene;
    double dt_s;
    EngineKind engine_kind;
    std::unique_ptr<PhysicsEngine> sim;
    SceneWorld world;
    double tau_applied_Nm[kMaxJoints] = {0};  // last step's motor torque + gravity compensation (JointState TauJ)
    double tau_motor_Nm[kMaxJoints] = {0};    // this step's: the guard's (zero while held)
    double tau_friction_Nm[kMaxJoints] = {0};

    PlantBody(const ArmModel &a, const Scene &s, double dt, EngineKind engine = EngineKind::Ode)
        : arm(a), scene(s), dt_s(dt), engine_kind(engine)
    {}
    // the arm at the scene's start posture in its world; practice: the operator model learns (--practice-out)
    bool init(bool practice, std::string &error);
    // step k: the arm's state, its kinematics and the scene's wrenches (wall_s times an external human's)
    void sense(long k, double wall_s, Sensed &s);
    // the motors' torque for this step: tau_motor from the guard, held = braked or not yet started
    void command(const Sensed &s, const double *tau_motor, bool held);
    // one engine step with the scene's wrenches applied
    void step(long k, const Sensed &s);
    // the operator model's arm impedance per task axis, into the report
    void human_impedance(PlantReport &r) const;
};

}  // namespace varimp
