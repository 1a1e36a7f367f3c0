#include "scene.hpp"

#include <vector>

#include "sim/scene_keys.hpp"  // generated from tools/varimp_tools/declared/scene.toml

namespace varimp {
namespace {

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

Scene::Scene()
{
    std::vector<Key> ks = scene_keys(*this);
    apply_defaults(ks);
}

const char *scene_kind_name(SceneKind k)
{
    static const char *names[] = {"free", "door", "field", "carving", "grinding"};
    return names[static_cast<int>(k)];
}

bool load_scene(const std::string &path, Scene &scene, std::string &error)
{
    Scene s = scene;  // the caller's scene stays untouched unless the whole file is good
    s.path = path;
    std::vector<Key> ks = scene_keys(s);
    std::vector<std::string> tables;
    if (!load_keys(path, ks, tables, error)) return false;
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
    return keys_help(scene_keys(s));
}

std::string scene_toml(const Scene &scene)
{
    Scene s = scene;
    return keys_toml(scene_keys(s), [&](const Key &k) {
        return !table_allowed(k.table, s.kind) || (k.given == &s.origin_given && !s.origin_given) ||
               (k.text == &s.human.feedforward_file && s.human.feedforward_file.empty());
    });
}

}  // namespace varimp
