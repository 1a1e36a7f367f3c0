// The scene's world around the arm, step by step: the door (a body the engine builds) and the wrenches on
// the TCP (the human, the virtual field, the surface contact), all evaluated at the TCP state of the step.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "door.hpp"
#include "human_operator.hpp"
#include "engine.hpp"
#include "scene.hpp"

namespace varimp {

struct SceneWrenches {
    Eigen::Matrix<double, 6, 1> human, disturbance, contact;  // (force [N], torque [Nm]) at the TCP, O frame
    Eigen::Vector3d target_m = Eigen::Vector3d::Zero();       // human target in O (model source)
    Eigen::Vector3d target_v_m_s = Eigen::Vector3d::Zero();   // its velocity in O (zero while it stands)
    int pass = -1;                                            // the human's pass (model source)
    bool target_moving = false;                               // the target moves (paper 2's task window)
    double depth_m = 0.0;                                     // surface penetration (contact scenes)
};

class SceneWorld {
public:
    // start_tcp_m: the TCP at the start posture (the door handle, the default task origin). The bodies the
    // engine is to build besides the arm go into world; false + message.
    bool plan(const Scene &scene, const Eigen::Vector3d &start_tcp_m, WorldSpec &world, std::string &error);
    // The engine that built them (after its init).
    void attach(PhysicsEngine &engine);
    // Wrenches for the step at time t from the TCP position and linear velocity (O frame). The external
    // human wrench (CAN or LCM source) is what set_external_human gave last, or zero once it has expired.
    SceneWrenches evaluate(double t_s, const Eigen::Vector3d &p_m, const Eigen::Vector3d &v_m_s, double wall_s);
    void set_external_human(const Eigen::Matrix<double, 6, 1> &w, double valid_until_wall_s);
    // Puts the wrenches on the hand at the TCP and the door's torques on its hinge, for the next step.
    void apply(const SceneWrenches &w, const Eigen::Vector3d &p_m, double t_s);
    const Door *door() const { return has_door_ ? &door_ : nullptr; }
    const HumanOperator &human() const { return human_; }
    // Practice (varimp_plant --practice-out): from now on every evaluate() feeds the human arm's feedback force
    // to feedback-error learning; practice_learned() is the feedforward profile the next trial starts from.
    void start_practice();
    FeedforwardProfile practice_learned() const;
    const Eigen::Vector3d &origin_m() const { return origin_; }

private:
    Scene scene_{};
    PhysicsEngine *engine_ = nullptr;
    Door door_;
    bool has_door_ = false;
    HumanOperator human_;
    std::unique_ptr<PracticeTrial> practice_;
    Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 6, 1> external_ = Eigen::Matrix<double, 6, 1>::Zero();
    double external_until_s_ = -1.0;
};

}  // namespace varimp
