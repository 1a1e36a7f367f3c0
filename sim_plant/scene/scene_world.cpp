#include "scene_world.hpp"

#include "surface_contact.hpp"
#include "virtual_field.hpp"

namespace varimp {

bool SceneWorld::plan(const Scene &scene, const Eigen::Vector3d &start_tcp_m, WorldSpec &world, std::string &error)
{
    scene_ = scene;
    const bool contact = scene.kind == SceneKind::Carving || scene.kind == SceneKind::Grinding;
    const bool curved = scene.kind == SceneKind::Grinding;
    human_.init(scene.human, contact ? &scene_.contact : nullptr, curved,
                scene.kind == SceneKind::Field ? &scene_.field : nullptr);
    if (scene.origin_given) {
        origin_ = Eigen::Vector3d(scene.origin_m[0], scene.origin_m[1], scene.origin_m[2]);
    } else if (scene.human.source == HumanSource::Model) {
        Eigen::Vector3d start = human_.path_start_m();
        if (contact) start[2] = surface_at(scene.contact, curved, start[0], start[1]).height_m;  // tool on the surface
        origin_ = start_tcp_m - start;
    } else {
        origin_ = start_tcp_m;
    }
    if (scene.kind == SceneKind::Door) {
        if (!door_.plan(start_tcp_m, scene.door, world, error)) return false;
        has_door_ = true;
    }
    return true;
}

void SceneWorld::attach(PhysicsEngine &engine)
{
    engine_ = &engine;
    door_.attach(engine);
}

void SceneWorld::start_practice()
{
    const HumanParams &h = scene_.human;
    practice_ = std::make_unique<PracticeTrial>(h.feedforward.empty() ? zero_profile(h.iterations, h.practice_nodes)
                                                                      : h.feedforward);
}

FeedforwardProfile SceneWorld::practice_learned() const
{
    return practice_ ? practice_->learned(scene_.human.practice_retention, scene_.human.practice_rate,
                                          scene_.human.practice_spread)
                     : FeedforwardProfile{};
}

void SceneWorld::set_external_human(const Eigen::Matrix<double, 6, 1> &w, double valid_until_wall_s)
{
    external_ = w;
    external_until_s_ = valid_until_wall_s;
}

SceneWrenches SceneWorld::evaluate(double t, const Eigen::Vector3d &p, const Eigen::Vector3d &v, double wall_s)
{
    SceneWrenches w;
    w.human.setZero();
    w.disturbance.setZero();
    w.contact.setZero();
    const Eigen::Vector3d x = p - origin_;
    switch (scene_.human.source) {
    case HumanSource::None: break;
    case HumanSource::Model: {
        const HumanTarget h = human_.target(t);
        w.human.head<3>() = human_.force_N(h, x, v);
        if (practice_) practice_->observe(h.progress, human_.feedback_N(h, x, v).head<2>());
        w.target_m = h.p_m + origin_;
        w.target_v_m_s = h.v_m_s;
        w.pass = h.pass;
        w.target_moving = h.moving;
        break;
    }
    case HumanSource::Can:
    case HumanSource::Lcm:
        if (wall_s <= external_until_s_) w.human = external_;
        break;
    }
    if (scene_.kind == SceneKind::Field) w.disturbance.head<3>() = field_force(scene_.field, x, v);
    if (scene_.kind == SceneKind::Carving || scene_.kind == SceneKind::Grinding)
        w.contact.head<3>() = contact_force(scene_.contact, scene_.kind == SceneKind::Grinding, x, v, t, &w.depth_m);
    if (has_door_) w.contact.head<3>() = door_.hand_force_N();  // the handle on the hand, last step
    return w;
}

void SceneWorld::apply(const SceneWrenches &w, const Eigen::Vector3d &p, double t)
{
    Eigen::Matrix<double, 6, 1> total = w.human + w.disturbance;
    if (!has_door_) total += w.contact;  // the door's contact is the grasp, already in the engine
    engine_->add_hand_wrench(total.head<3>(), p, total.tail<3>());
    if (has_door_) door_.apply(t);
}

}  // namespace varimp
