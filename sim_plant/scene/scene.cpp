#include "scene.hpp"

#include <vector>

#include "common/toml_keys.hpp"

namespace varimp {
namespace {

// Integer keys are read into a long shadow and copied out by the caller (see Shadows).
struct Shadows {
    long level = 0, iterations = 1, seed = 1, practice_nodes = 100;
};

// [door] (paper 1), [field] (paper 2, Section V), [contact] (Section VI) and [human]: each table's keys
void add_door_keys(DoorParams &d, std::vector<Key> &k)
{
    k.push_back(real("door", "radius_m", &d.radius_m, 1, 0.05, 2.0, "m", "hinge axis to handle"));
    k.push_back(real("door", "mass_kg", &d.mass_kg, 1, 0.1, 100.0, "kg", "panel mass (a rod hinge to handle)"));
    k.push_back(real("door", "friction_Nm", &d.friction_Nm, 1, 0.0, 50.0, "Nm", "hinge Coulomb friction"));
    k.push_back(real("door", "spring_Nm_rad", &d.spring_Nm_rad, 1, 0.0, 500.0, "Nm/rad", "closing spring"));
    k.push_back(real("door", "hinge_offset_m", d.hinge_offset_m, 2, -0.5, 0.5, "m",
                     "hinge (x, y) off its nominal place (paper 1's position uncertainty)"));
    k.push_back(choice(
        "door", "grasp", &d.grasp, "compliant|rigid", {"rigid", "compliant"},
        "the hand on the handle: compliant (a spring-damper, the soft hand of paper 1) or rigid (a ball joint)"));
    k.push_back(real("door", "grasp_stiffness_N_m", &d.grasp_stiffness_N_m, 1, 10.0, 1e6, "N/m",
                     "compliant grasp: translational stiffness between hand and handle (isotropic)"));
    k.push_back(real("door", "grasp_damping_Ns_m", &d.grasp_damping_Ns_m, 1, 0.0, 1e4, "Ns/m",
                     "compliant grasp: translational damping between hand and handle"));
    k.push_back(real("door.intervention", "torque_Nm", &d.intervention_Nm, 1, -200.0, 200.0, "Nm",
                     "resisting torque on the door (positive closes it)"));
    k.push_back(real("door.intervention", "start_s", &d.intervention_start_s, 1, 0.0, 1e6, "s", "window start"));
    k.push_back(real("door.intervention", "end_s", &d.intervention_end_s, 1, 0.0, 1e6, "s", "window end"));
}

void add_field_keys(FieldParams &f, Shadows &sh, std::vector<Key> &k)
{
    k.push_back(choice("field", "kind", &f.kind, "linear|periodic", {"linear", "periodic"},
                       "paper 2's non-repetitive (linear) or repetitive (periodic) virtual field"));
    k.push_back(integer("field", "level", &sh.level, 0, 5, "paper 2 Section V-C level L = 1..5; 0: the explicit keys"));
    k.push_back(real("field", "k_N_m", f.k_N_m, 2, -1e4, 1e4, "N/m", "stiffness coefficients (x, y)"));
    k.push_back(real("field", "b_Ns_m", f.b_Ns_m, 2, -1e3, 1e3, "Ns/m", "viscosity coefficients (x, y)"));
    k.push_back(real("field", "wk_rad_m", f.wk_rad_m, 2, 0.0, 1e4, "rad/m", "periodic: wave numbers of k (x, y)"));
    k.push_back(real("field", "wb_rad_m", f.wb_rad_m, 2, 0.0, 1e4, "rad/m", "periodic: wave numbers of b (x, y)"));
}

void add_contact_keys(ContactParams &c, std::vector<Key> &k)
{
    k.push_back(real("contact", "stiffness_N_m", &c.stiffness_N_m, 1, 0.0, 1e6, "N/m", "normal stiffness"));
    k.push_back(real("contact", "damping_Ns_m", &c.damping_Ns_m, 1, 0.0, 1e4, "Ns/m", "normal damping"));
    k.push_back(real("contact", "drag_Ns_m", &c.drag_Ns_m, 1, 0.0, 1e4, "Ns/m", "tangential cutting drag in contact"));
    k.push_back(real("contact", "mu", &c.mu, 1, 0.0, 2.0, "", "Coulomb friction coefficient"));
    k.push_back(real("contact", "v_eps_m_s", &c.v_eps_m_s, 1, 1e-6, 1.0, "m/s", "Coulomb smoothing velocity"));
    k.push_back(
        real("contact", "offset_m", &c.offset_m, 1, -0.2, 0.2, "m", "surface height at the origin - start TCP z"));
    k.push_back(
        real("contact", "curvature_radius_m", &c.curvature_radius_m, 1, 0.05, 10.0, "m", "grinding bump radius"));
    k.push_back(real("contact", "roughness_m", &c.roughness_m, 1, 0.0, 0.01, "m", "roughness amplitude"));
    k.push_back(real("contact", "roughness_wavelength_m", &c.roughness_wavelength_m, 1, 1e-3, 1.0, "m",
                     "roughness wavelength"));
    k.push_back(real("contact", "tool_amplitude_N", &c.tool_amplitude_N, 1, 0.0, 100.0, "N", "rotary tool vibration"));
    k.push_back(real("contact", "tool_frequency_Hz", &c.tool_frequency_Hz, 1, 0.0, 250.0, "Hz",
                     "tool vibration frequency (<= 250: a quarter of the 1 kHz step)"));
}

void add_human_keys(HumanParams &h, Shadows &sh, std::vector<Key> &k)
{
    k.push_back(choice("human", "source", &h.source, "none|model|can|lcm", {"none", "model", "can", "lcm"},
                       "who pushes: nobody, the operator model, CAN FtWrench frames, LCM human_force_t"));
    k.push_back(real("human", "K_h_N_m", &h.K_h_N_m, 1, 0.0, 1e4, "N/m", "arm stiffness (eq. 2)"));
    k.push_back(real("human", "K_hv_Ns_m", &h.K_hv_Ns_m, 1, 0.0, 1e3, "Ns/m", "arm viscosity (eq. 2)"));
    k.push_back(
        boolean("human", "practised", &h.practised,
                "a practised subject: impedance raised by the field's divergence, feedforward_file's internal model"));
    k.push_back(real("human", "cocontraction", &h.cocontraction, 1, 0.0, 10.0, "",
                     "practised: the field's largest divergence along the path added to K_h and K_hv, times this"));
    k.push_back(text("human", "feedforward_file", &h.feedforward_file,
                     "practised: the learned feedforward over the task's progress (CSV progress,F_x_N,F_y_N; "
                     "varimp_plant --practice-out writes it; relative to the scene file)"));
    k.push_back(real("human", "practice_retention", &h.practice_retention, 1, 0.0, 1.0, "",
                     "--practice-out: the fraction of its feedforward a trial keeps (state-space adaptation's A)"));
    k.push_back(
        real("human", "practice_rate", &h.practice_rate, 1, 0.0, 1.0, "",
             "--practice-out: the fraction of the arm's feedback force the feedforward takes over per trial (B)"));
    k.push_back(real("human", "practice_spread", &h.practice_spread, 1, 0.0, 1.0, "passes",
                     "--practice-out: width (std) of the Gaussian over the progress a node's learning spreads across"));
    k.push_back(integer("human", "practice_nodes", &sh.practice_nodes, 2, 10000,
                        "--practice-out: feedforward nodes per pass when the scene has no feedforward_file"));
    k.push_back(real("human", "M_h_kg", &h.M_h_kg, 1, 0.0, 100.0, "kg", "feedforward inertia of the robot (eq. 2)"));
    k.push_back(
        real("human", "B_h_Ns_m", &h.B_h_Ns_m, 1, 0.0, 1e3, "Ns/m", "feedforward damping of the robot (eq. 2)"));
    k.push_back(choice("human", "target", &h.target, "circle|eight|arc", {"circle", "eight", "arc"},
                       "path of the target: circle, the \"8\", an arc back and forth"));
    k.push_back(real("human", "size_m", &h.size_m, 1, 1e-3, 0.5, "m", "circle radius, \"8\" half-width, arc radius"));
    k.push_back(real("human", "arc_span_rad", &h.arc_span_rad, 1, 0.1, 6.0, "rad", "arc: swept angle"));
    k.push_back(real("human", "period_s", &h.period_s, 1, 0.5, 600.0, "s", "nominal duration of one pass"));
    k.push_back(integer("human", "iterations", &sh.iterations, 1, 1000, "passes of the path in one trial"));
    k.push_back(real("human", "timing_variation", &h.timing_variation, 1, 0.0, 0.3, "",
                     "relative std of each pass's duration"));
    k.push_back(real("human", "pause_s", &h.pause_s, 1, 0.0, 60.0, "s", "standing still between passes"));
    k.push_back(real("human", "start_s", &h.start_s, 1, 0.0, 600.0, "s", "the target waits this long at the start"));
    k.push_back(real("human", "press_m", &h.press_m, 1, 0.0, 0.05, "m", "contact scenes: target below the surface"));
    k.push_back(integer("human", "seed", &sh.seed, 0, 4294967295.0, "seed of the timing variation"));
    k.push_back(real("human", "can_timeout_ms", &h.can_timeout_ms, 1, 1.0, 10000.0, "ms",
                     "source = can: a FtWrench frame holds this long (dead-man)"));
    k.push_back(real("human", "max_force_N", &h.max_force_N, 1, 0.1, 1000.0, "N",
                     "source = can | lcm: a wrench with a larger force is refused, not applied"));
    k.push_back(real("human", "max_torque_Nm", &h.max_torque_Nm, 1, 0.01, 200.0, "Nm",
                     "source = can | lcm: a wrench with a larger torque is refused"));
    k.push_back(real("human", "max_rate_hz", &h.max_rate_hz, 1, 1.0, 100000.0, "Hz",
                     "source = lcm: messages faster than this (over 1 s) are refused"));
}

std::vector<Key> keys(Scene &s, Shadows &sh)
{
    std::vector<Key> k;
    k.push_back(choice("scene", "kind", &s.kind, "free|door|field|carving|grinding",
                       {"free", "door", "field", "carving", "grinding"}, "what the world holds besides the robot"));
    k.push_back(real("scene", "duration_s", &s.duration_s, 1, 1e-3, 1e6, "s", "simulated time to run"));
    k.push_back(real("scene", "origin_m", s.origin_m, 3, -2.0, 2.0, "m",
                     "task origin in O (default: the human path start or the field rest point at the start TCP)",
                     &s.origin_given));
    k.push_back(real("arm", "q0_rad", s.q0_rad, kMaxJoints, -3.2, 3.8, "rad", "start posture, at rest"));
    k.push_back(boolean("arm", "gravity_compensation", &s.gravity_compensation,
                        "the robot compensates its own gravity (as the Panda)"));
    k.push_back(choice("friction", "model", &s.friction.model, "off|viscous|identified",
                       {"off", "viscous", "identified"}, "joint friction in the plant"));
    k.push_back(real("friction", "viscous_Nms_rad", s.friction.viscous_Nms_rad, kMaxJoints, 0.0, 10.0, "Nms/rad",
                     "viscous coefficients (explicit torque: above ~10 the wrist goes unstable at 1 kHz)"));
    k.push_back(
        real("friction", "phi1_Nm", s.friction.phi1_Nm, kMaxJoints, 0.0, 10.0, "Nm", "identified model, level"));
    k.push_back(real("friction", "phi2_s_rad", s.friction.phi2_s_rad, kMaxJoints, 0.0, 1000.0, "s/rad",
                     "identified model, steepness (required with model = identified)", &s.friction.phi23_given));
    k.push_back(real("friction", "phi3_rad_s", s.friction.phi3_rad_s, kMaxJoints, -1.0, 1.0, "rad/s",
                     "identified model, velocity offset (required with model = identified)", &s.friction.phi23_given));
    add_door_keys(s.door, k);
    add_field_keys(s.field, sh, k);
    add_contact_keys(s.contact, k);
    add_human_keys(s.human, sh, k);
    return k;
}

// The tables a scene kind may hold besides scene, arm, friction and human.
bool table_allowed(const std::string &table, SceneKind kind)
{
    if (table == "scene" || table == "arm" || table == "friction" || table == "human") return true;
    if (table == "door" || table == "door.intervention") return kind == SceneKind::Door;
    if (table == "field") return kind == SceneKind::Field;
    if (table == "contact") return kind == SceneKind::Carving || kind == SceneKind::Grinding;
    return false;
}

bool check(const std::string &file, Scene &s, const std::vector<std::string> &tables, std::string &error)
{
    for (const std::string &t : tables)
        if (!table_allowed(t, s.kind)) {
            error = file + ": table [" + t + "] does not apply to scene.kind = \"" + scene_kind_name(s.kind) + "\"";
            return false;
        }
    if (s.friction.model == FrictionModel::Identified && !s.friction.phi23_given) {
        error = file +
                ": friction.phi2_s_rad and friction.phi3_rad_s are required with friction.model = \"identified\" "
                "(only phi1 is in the reference)";
        return false;
    }
    if (s.door.intervention_end_s < s.door.intervention_start_s) {
        error = file + ": door.intervention.end_s is before door.intervention.start_s";
        return false;
    }
    if (s.kind == SceneKind::Grinding && s.human.source == HumanSource::Model &&
        s.human.size_m >= s.contact.curvature_radius_m) {
        error = file + ": human.size_m must be smaller than contact.curvature_radius_m (the path leaves the bump)";
        return false;
    }
    return true;
}

void apply_level(FieldParams &f)
{
    if (f.level == 0) return;
    const double L = f.level;
    if (f.kind == FieldKind::Linear) {
        f.k_N_m[0] = f.k_N_m[1] = 8.0 * (1.0 + 5.0 * L);
        f.b_Ns_m[0] = f.b_Ns_m[1] = 0.4 * (1.0 + 2.0 * L);
    } else {
        f.k_N_m[0] = f.k_N_m[1] = 20.0 * (1.0 + 3.0 * L);
        f.b_Ns_m[0] = f.b_Ns_m[1] = 8.0 * (1.0 + L);
        f.wk_rad_m[0] = f.wk_rad_m[1] = f.wb_rad_m[0] = f.wb_rad_m[1] = 10.0;
    }
}

}  // namespace

const char *scene_kind_name(SceneKind k)
{
    static const char *names[] = {"free", "door", "field", "carving", "grinding"};
    return names[static_cast<int>(k)];
}

bool load_scene(const std::string &path, Scene &scene, std::string &error)
{
    Scene s = scene;  // the caller's scene stays untouched unless the whole file is good
    s.path = path;
    Shadows sh{s.field.level, s.human.iterations, s.human.seed, s.human.practice_nodes};
    std::vector<Key> ks = keys(s, sh);
    std::vector<std::string> tables;
    if (!load_keys(path, ks, tables, error)) return false;
    s.field.level = static_cast<int>(sh.level);
    s.human.iterations = static_cast<int>(sh.iterations);
    s.human.seed = static_cast<unsigned>(sh.seed);
    s.human.practice_nodes = static_cast<int>(sh.practice_nodes);
    if (!check(path, s, tables, error)) return false;
    HumanParams &h = s.human;
    if (!h.feedforward_file.empty()) {
        const std::string::size_type slash = path.rfind('/');
        const std::string file = (h.feedforward_file[0] == '/' || slash == std::string::npos)
                                     ? h.feedforward_file
                                     : path.substr(0, slash + 1) + h.feedforward_file;
        std::string why;
        if (!load_profile(file, h.iterations, h.max_force_N, h.feedforward, why)) {
            error = path + ": human.feedforward_file: " + why;
            return false;
        }
        h.feedforward_file = file;  // as resolved here, so that the printed scene loads again from anywhere here
    }
    apply_level(s.field);
    scene = s;
    return true;
}

std::string scene_help()
{
    Scene s;
    Shadows sh;
    return keys_help(keys(s, sh));
}

std::string scene_toml(const Scene &scene)
{
    Scene s = scene;
    Shadows sh{s.field.level, s.human.iterations, s.human.seed, s.human.practice_nodes};
    return keys_toml(keys(s, sh), [&](const Key &k) {
        return !table_allowed(k.table, s.kind) || (k.given == &s.origin_given && !s.origin_given) ||
               (k.text == &s.human.feedforward_file && s.human.feedforward_file.empty());
    });
}

}  // namespace varimp
