#include "scene.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

#include <toml++/toml.h>

namespace varimp {
namespace {

enum class Type { Real, Integer, Boolean, Choice };

// One key of the scene file, bound to its field in one Scene. Real keys may be arrays of n values.
struct Key {
    Key(const char *t, const char *nm, Type ty, double l, double h, const char *u, const char *hp)
        : table(t), name(nm), type(ty), lo(l), hi(h), unit(u), help(hp) {}
    const char *table, *name;
    Type type;
    double lo, hi;
    const char *unit, *help;
    double *real = nullptr;
    int n = 1;
    long *integer_out = nullptr;
    bool *boolean = nullptr;
    const char *choices = nullptr;                       // "a|b|c"
    std::function<bool(const std::string &)> set_choice; // false: not one of choices
    std::function<std::string()> get_choice;
    bool *given = nullptr;                               // set when the file holds the key
};

template <class E>
Key choice(const char *table, const char *name, E *field, const char *choices, std::vector<const char *> names,
           const char *help)
{
    Key k{table, name, Type::Choice, 0, 0, "", help};
    k.choices = choices;
    k.set_choice = [field, names](const std::string &s) {
        for (size_t i = 0; i < names.size(); ++i)
            if (s == names[i]) { *field = static_cast<E>(i); return true; }
        return false;
    };
    k.get_choice = [field, names] { return std::string(names[static_cast<size_t>(*field)]); };
    return k;
}

Key real(const char *table, const char *name, double *field, int n, double lo, double hi, const char *unit,
         const char *help, bool *given = nullptr)
{
    Key k{table, name, Type::Real, lo, hi, unit, help};
    k.real = field;
    k.n = n;
    k.given = given;
    return k;
}

// Integer keys are read into a long shadow and copied out by the caller (see Shadows).
struct Shadows {
    long level = 0, iterations = 1, seed = 1;
};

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
    Key g{"arm", "gravity_compensation", Type::Boolean, 0, 0, "", "the robot compensates its own gravity (as the Panda)"};
    g.boolean = &s.gravity_compensation;
    k.push_back(g);
    k.push_back(choice("friction", "model", &s.friction.model, "off|viscous|identified", {"off", "viscous", "identified"},
                       "joint friction in the plant"));
    k.push_back(real("friction", "viscous_Nms_rad", s.friction.viscous_Nms_rad, kMaxJoints, 0.0, 10.0, "Nms/rad",
                     "viscous coefficients (explicit torque: above ~10 the wrist goes unstable at 1 kHz)"));
    k.push_back(real("friction", "phi1_Nm", s.friction.phi1_Nm, kMaxJoints, 0.0, 10.0, "Nm", "identified model, level"));
    k.push_back(real("friction", "phi2_s_rad", s.friction.phi2_s_rad, kMaxJoints, 0.0, 1000.0, "s/rad",
                     "identified model, steepness (required with model = identified)", &s.friction.phi23_given));
    k.push_back(real("friction", "phi3_rad_s", s.friction.phi3_rad_s, kMaxJoints, -1.0, 1.0, "rad/s",
                     "identified model, velocity offset (required with model = identified)", &s.friction.phi23_given));
    k.push_back(real("door", "radius_m", &s.door.radius_m, 1, 0.05, 2.0, "m", "hinge axis to handle"));
    k.push_back(real("door", "mass_kg", &s.door.mass_kg, 1, 0.1, 100.0, "kg", "panel mass (a rod hinge to handle)"));
    k.push_back(real("door", "friction_Nm", &s.door.friction_Nm, 1, 0.0, 50.0, "Nm", "hinge Coulomb friction"));
    k.push_back(real("door", "spring_Nm_rad", &s.door.spring_Nm_rad, 1, 0.0, 500.0, "Nm/rad", "closing spring"));
    k.push_back(real("door", "hinge_offset_m", s.door.hinge_offset_m, 2, -0.5, 0.5, "m",
                     "hinge (x, y) off its nominal place (paper 1's position uncertainty)"));
    k.push_back(real("door.intervention", "torque_Nm", &s.door.intervention_Nm, 1, -200.0, 200.0, "Nm",
                     "resisting torque on the door (positive closes it)"));
    k.push_back(real("door.intervention", "start_s", &s.door.intervention_start_s, 1, 0.0, 1e6, "s", "window start"));
    k.push_back(real("door.intervention", "end_s", &s.door.intervention_end_s, 1, 0.0, 1e6, "s", "window end"));
    k.push_back(choice("field", "kind", &s.field.kind, "linear|periodic", {"linear", "periodic"},
                       "paper 2's non-repetitive (linear) or repetitive (periodic) virtual field"));
    Key lv{"field", "level", Type::Integer, 0, 5, "", "paper 2 Section V-C level L = 1..5; 0: the explicit keys"};
    lv.integer_out = &sh.level;
    k.push_back(lv);
    k.push_back(real("field", "k_N_m", s.field.k_N_m, 2, -1e4, 1e4, "N/m", "stiffness coefficients (x, y)"));
    k.push_back(real("field", "b_Ns_m", s.field.b_Ns_m, 2, -1e3, 1e3, "Ns/m", "viscosity coefficients (x, y)"));
    k.push_back(real("field", "wk_rad_m", s.field.wk_rad_m, 2, 0.0, 1e4, "rad/m", "periodic: wave numbers of k (x, y)"));
    k.push_back(real("field", "wb_rad_m", s.field.wb_rad_m, 2, 0.0, 1e4, "rad/m", "periodic: wave numbers of b (x, y)"));
    ContactParams &c = s.contact;
    k.push_back(real("contact", "stiffness_N_m", &c.stiffness_N_m, 1, 0.0, 1e6, "N/m", "normal stiffness"));
    k.push_back(real("contact", "damping_Ns_m", &c.damping_Ns_m, 1, 0.0, 1e4, "Ns/m", "normal damping"));
    k.push_back(real("contact", "drag_Ns_m", &c.drag_Ns_m, 1, 0.0, 1e4, "Ns/m", "tangential cutting drag in contact"));
    k.push_back(real("contact", "mu", &c.mu, 1, 0.0, 2.0, "", "Coulomb friction coefficient"));
    k.push_back(real("contact", "v_eps_m_s", &c.v_eps_m_s, 1, 1e-6, 1.0, "m/s", "Coulomb smoothing velocity"));
    k.push_back(real("contact", "offset_m", &c.offset_m, 1, -0.2, 0.2, "m", "surface height at the origin - start TCP z"));
    k.push_back(real("contact", "curvature_radius_m", &c.curvature_radius_m, 1, 0.05, 10.0, "m", "grinding bump radius"));
    k.push_back(real("contact", "roughness_m", &c.roughness_m, 1, 0.0, 0.01, "m", "roughness amplitude"));
    k.push_back(real("contact", "roughness_wavelength_m", &c.roughness_wavelength_m, 1, 1e-3, 1.0, "m", "roughness wavelength"));
    k.push_back(real("contact", "tool_amplitude_N", &c.tool_amplitude_N, 1, 0.0, 100.0, "N", "rotary tool vibration"));
    k.push_back(real("contact", "tool_frequency_Hz", &c.tool_frequency_Hz, 1, 0.0, 250.0, "Hz",
                     "tool vibration frequency (<= 250: a quarter of the 1 kHz step)"));
    HumanParams &h = s.human;
    k.push_back(choice("human", "source", &h.source, "none|model|can|lcm", {"none", "model", "can", "lcm"},
                       "who pushes: nobody, the operator model, CAN FtWrench frames, LCM human_force_t"));
    k.push_back(real("human", "K_h_N_m", &h.K_h_N_m, 1, 0.0, 1e4, "N/m", "arm stiffness (eq. 2)"));
    k.push_back(real("human", "K_hv_Ns_m", &h.K_hv_Ns_m, 1, 0.0, 1e3, "Ns/m", "arm viscosity (eq. 2)"));
    k.push_back(real("human", "M_h_kg", &h.M_h_kg, 1, 0.0, 100.0, "kg", "feedforward inertia of the robot (eq. 2)"));
    k.push_back(real("human", "B_h_Ns_m", &h.B_h_Ns_m, 1, 0.0, 1e3, "Ns/m", "feedforward damping of the robot (eq. 2)"));
    k.push_back(choice("human", "target", &h.target, "circle|eight|arc", {"circle", "eight", "arc"},
                       "path of the target: circle, the \"8\", an arc back and forth"));
    k.push_back(real("human", "size_m", &h.size_m, 1, 1e-3, 0.5, "m", "circle radius, \"8\" half-width, arc radius"));
    k.push_back(real("human", "arc_span_rad", &h.arc_span_rad, 1, 0.1, 6.0, "rad", "arc: swept angle"));
    k.push_back(real("human", "period_s", &h.period_s, 1, 0.5, 600.0, "s", "nominal duration of one pass"));
    Key it{"human", "iterations", Type::Integer, 1, 1000, "", "passes of the path in one trial"};
    it.integer_out = &sh.iterations;
    k.push_back(it);
    k.push_back(real("human", "timing_variation", &h.timing_variation, 1, 0.0, 0.3, "", "relative std of each pass's duration"));
    k.push_back(real("human", "pause_s", &h.pause_s, 1, 0.0, 60.0, "s", "standing still between passes"));
    k.push_back(real("human", "start_s", &h.start_s, 1, 0.0, 600.0, "s", "the target waits this long at the start"));
    k.push_back(real("human", "press_m", &h.press_m, 1, 0.0, 0.05, "m", "contact scenes: target below the surface"));
    Key sd{"human", "seed", Type::Integer, 0, 4294967295.0, "", "seed of the timing variation"};
    sd.integer_out = &sh.seed;
    k.push_back(sd);
    k.push_back(real("human", "can_timeout_ms", &h.can_timeout_ms, 1, 1.0, 10000.0, "ms",
                     "source = can: a FtWrench frame holds this long (dead-man)"));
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

std::string at(const toml::node &n)
{
    return ":" + std::to_string(n.source().begin.line);
}

bool read_key(const std::string &file, const Key &k, const toml::node &v, std::string &error)
{
    const std::string where = file + at(v) + ": " + k.table + "." + k.name;
    auto number = [&](const toml::node &x, double &out) {
        if (x.is_floating_point()) out = *x.value<double>();
        else if (x.is_integer()) out = static_cast<double>(*x.value<int64_t>());
        else return false;
        return true;
    };
    auto in_range = [&](double x, const std::string &what) {
        if (!std::isfinite(x) || x < k.lo || x > k.hi) {
            char buf[160];
            std::snprintf(buf, sizeof buf, ": %s%g is outside [%g, %g]%s%s", what.c_str(), x, k.lo, k.hi,
                          *k.unit ? " " : "", k.unit);
            error = where + buf;
            return false;
        }
        return true;
    };
    switch (k.type) {
    case Type::Boolean:
        if (!v.is_boolean()) { error = where + ": must be true or false"; return false; }
        *k.boolean = *v.value<bool>();
        return true;
    case Type::Choice:
        if (!v.is_string() || !k.set_choice(*v.value<std::string>())) {
            error = where + ": must be one of " + k.choices + " (a quoted string)";
            return false;
        }
        return true;
    case Type::Integer: {
        if (!v.is_integer()) { error = where + ": must be an integer"; return false; }
        const double x = static_cast<double>(*v.value<int64_t>());
        if (!in_range(x, "")) return false;
        *k.integer_out = static_cast<long>(x);
        return true;
    }
    case Type::Real:
        if (k.n == 1) {
            double x;
            if (!number(v, x)) { error = where + ": must be a number"; return false; }
            if (!in_range(x, "")) return false;
            *k.real = x;
        } else {
            const toml::array *a = v.as_array();
            if (!a || static_cast<int>(a->size()) != k.n) {
                error = where + ": must be an array of " + std::to_string(k.n) + " numbers";
                return false;
            }
            double tmp[kMaxJoints];
            for (int i = 0; i < k.n; ++i) {
                if (!number(*a->get(static_cast<size_t>(i)), tmp[i])) {
                    error = where + "[" + std::to_string(i) + "]: must be a number";
                    return false;
                }
                if (!in_range(tmp[i], "[" + std::to_string(i) + "] = ")) return false;
            }
            for (int i = 0; i < k.n; ++i) k.real[i] = tmp[i];
        }
        if (k.given) *k.given = true;
        return true;
    }
    return false;
}

bool walk(const std::string &file, const toml::table &tbl, const std::string &prefix, std::vector<Key> &ks,
          std::vector<std::string> &tables, std::string &error)
{
    for (auto &&[name, node] : tbl) {
        const std::string key(name.str());
        if (node.is_table() && (prefix.empty() || prefix == "door")) {
            const std::string sub = prefix.empty() ? key : prefix + "." + key;
            bool known = false;
            for (const Key &k : ks) known = known || sub == k.table;
            if (!known) { error = file + at(node) + ": unknown table [" + sub + "]"; return false; }
            tables.push_back(sub);
            if (!walk(file, *node.as_table(), sub, ks, tables, error)) return false;
            continue;
        }
        if (prefix.empty()) { error = file + at(node) + ": '" + key + "' must be inside a table (e.g. [scene])"; return false; }
        const Key *match = nullptr;
        for (const Key &k : ks)
            if (prefix == k.table && key == k.name) match = &k;
        if (!match) { error = file + at(node) + ": unknown key " + prefix + "." + key; return false; }
        if (!read_key(file, *match, node, error)) return false;
    }
    return true;
}

bool check(const std::string &file, Scene &s, const std::vector<std::string> &tables, std::string &error)
{
    for (const std::string &t : tables)
        if (!table_allowed(t, s.kind)) {
            error = file + ": table [" + t + "] does not apply to scene.kind = \"" + scene_kind_name(s.kind) + "\"";
            return false;
        }
    if (s.friction.model == FrictionModel::Identified && !s.friction.phi23_given) {
        error = file + ": friction.phi2_s_rad and friction.phi3_rad_s are required with friction.model = \"identified\" "
                       "(only phi1 is in the reference)";
        return false;
    }
    if (s.door.intervention_end_s < s.door.intervention_start_s) {
        error = file + ": door.intervention.end_s is before door.intervention.start_s";
        return false;
    }
    if (s.kind == SceneKind::Grinding && s.human.source == HumanSource::Model && s.human.size_m >= s.contact.curvature_radius_m) {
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

// Shortest text that reads back as the same double.
std::string number_text(double x)
{
    char buf[40];
    for (int digits = 6; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, x);
        if (std::strtod(buf, nullptr) == x) break;
    }
    return buf;
}

std::string value_text(const Key &k)
{
    switch (k.type) {
    case Type::Boolean: return *k.boolean ? "true" : "false";
    case Type::Choice: return "\"" + k.get_choice() + "\"";
    case Type::Integer: return std::to_string(*k.integer_out);
    case Type::Real:
        if (k.n == 1) return number_text(*k.real);
        std::string out = "[";
        for (int i = 0; i < k.n; ++i) out += (i ? ", " : "") + number_text(k.real[i]);
        return out + "]";
    }
    return "";
}

}  // namespace

const char *scene_kind_name(SceneKind k)
{
    static const char *names[] = {"free", "door", "field", "carving", "grinding"};
    return names[static_cast<int>(k)];
}

bool load_scene(const std::string &path, Scene &scene, std::string &error)
{
    if (!std::ifstream(path)) {
        error = path + ": cannot open the scene file";
        return false;
    }
    toml::table tbl;
    try {
        tbl = toml::parse_file(path);
    } catch (const toml::parse_error &e) {
        const auto &b = e.source().begin;
        error = path + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " + std::string(e.description());
        return false;
    }
    Scene s = scene;  // the caller's scene stays untouched unless the whole file is good
    s.path = path;
    Shadows sh;
    sh.level = s.field.level;
    sh.iterations = s.human.iterations;
    sh.seed = s.human.seed;
    std::vector<Key> ks = keys(s, sh);
    std::vector<std::string> tables;
    if (!walk(path, tbl, "", ks, tables, error)) return false;
    s.field.level = static_cast<int>(sh.level);
    s.human.iterations = static_cast<int>(sh.iterations);
    s.human.seed = static_cast<unsigned>(sh.seed);
    if (!check(path, s, tables, error)) return false;
    apply_level(s.field);
    scene = s;
    return true;
}

std::string scene_help()
{
    Scene s;
    Shadows sh;
    std::ostringstream out;
    std::string table;
    for (const Key &k : keys(s, sh)) {
        if (table != k.table) out << "[" << (table = k.table) << "]\n";
        out << "  " << k.name << " = " << value_text(k);
        if (k.type == Type::Real || k.type == Type::Integer) out << "   range [" << k.lo << ", " << k.hi << "]";
        if (k.type == Type::Choice) out << "   one of " << k.choices;
        if (*k.unit) out << " " << k.unit;
        out << "\n      " << k.help << "\n";
    }
    return out.str();
}

std::string scene_toml(const Scene &scene)
{
    Scene s = scene;
    Shadows sh;
    sh.level = s.field.level;
    sh.iterations = s.human.iterations;
    sh.seed = s.human.seed;
    std::ostringstream out;
    std::string table;
    for (const Key &k : keys(s, sh)) {
        if (!table_allowed(k.table, s.kind) || (k.given == &s.origin_given && !s.origin_given)) continue;
        if (table != k.table) out << "[" << (table = k.table) << "]\n";
        out << k.name << " = " << value_text(k) << "\n";
    }
    return out.str();
}

}  // namespace varimp
