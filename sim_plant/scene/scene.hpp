// A plant scene: everything the simulated world holds besides the robot, read from a TOML file. Every key is
// declared once in tools/varimp_tools/declared/scene.toml with its default, range and unit; `varimp_plant
// --scene-help` prints them all.
// Unknown tables or keys, wrong types, values out of range and malformed TOML are refused with a message
// naming the file, the key (as table.key) and, for syntax errors, the line and column.
//
// Frames: O = robot base frame. Task coordinates x = p_TCP - origin, in O axes; the origin defaults to the
// place that puts the human's path start (or the field's rest point) at the TCP's start position.
#pragma once

#include <string>

#include "arm_model.hpp"
#include "door.hpp"
#include "human_practice.hpp"

namespace varimp {

enum class SceneKind { Free, Door, Field, Carving, Grinding };
enum class FrictionModel { Off, Viscous, Identified };
enum class HumanSource { None, Model, Can, Lcm };
enum class TargetShape { Circle, Eight, Arc };
enum class FieldKind { Linear, Periodic };

// The scene's parameters. Their defaults, ranges and units are declared with their keys in
// tools/varimp_tools/declared/scene.toml (the build generates the key table, gen/sim/scene_keys.hpp): a Scene
// starts at those defaults; the fields below carry no second copy of them.

// Joint friction acting in the plant (ground truth reports it): off; viscous tau = -b dq; or the identified
// model of Gaz et al., tau = -(phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3))).
struct JointFrictionParams {
    FrictionModel model;
    double viscous_Nms_rad[kMaxJoints];
    double phi1_Nm[kMaxJoints];
    double phi2_s_rad[kMaxJoints];  // no usable default: the identified model needs them from the scene file
    double phi3_rad_s[kMaxJoints];
    bool phi23_given = false;
};

// Paper 2's virtual fields at the TCP, in the x-y plane of task coordinates (d_z = 0):
//  linear:   d_j = k_j x_j + b_j x_j'                                  (eq. 6 with x_e = 0)
//  periodic: d_x = k_x sin^2(wk_x x) x + b_x sin^2(wb_x x) x',  d_y = k_y cos^2(wk_y y) y + b_y cos^2(wb_y y) y'
// level = 1..5 sets Section V-C's coefficients (linear k = 8 (1 + 5 L), b = 0.4 (1 + 2 L); periodic
// k = 20 (1 + 3 L), b = 8 (1 + L), wk = wb = 10 rad/m); level = 0 takes the explicit keys (defaults:
// Sections V-A and V-B, linear k = 20, b = 4; periodic k = 28, wk = (160, 240), b = 4, wb = (80, 40)).
struct FieldParams {
    FieldKind kind;
    int level;
    double k_N_m[2], b_Ns_m[2];
    double wk_rad_m[2], wb_rad_m[2];
};

// Contact with a surface under the tool (carving: flat hard board; grinding: a rough cylindrical bump).
// Surface height over task coordinates: z_s(x, y) = offset - (R - sqrt(R^2 - x^2)) [grinding only]
//                                                 + a sin(2 pi x / lambda) sin(2 pi y / lambda) [roughness].
// Penetration depth delta along the normal n; normal force F_n = max(0, k delta + c delta'); tangential
// force -(c_t + mu F_n / sqrt(|v_t|^2 + v_eps^2)) v_t (cutting drag and smoothed Coulomb friction); while in
// contact the rotary tool adds a force of amplitude A rotating at f in the tangent plane.
struct ContactParams {
    double stiffness_N_m, damping_Ns_m;
    double drag_Ns_m, mu, v_eps_m_s;
    double offset_m;            // surface height at the origin relative to the start TCP
    double curvature_radius_m;  // grinding bump radius (carving: flat)
    double roughness_m, roughness_wavelength_m;
    double tool_amplitude_N, tool_frequency_Hz;
};

// The human operator of paper 2, eq. 2: f_h = M_h x_h'' + B_h x_h' - K_h (x - x_h) - K_hv (x' - x_h'), with
// the target x_h moving on a path in the x-y plane of task coordinates (z: the start height, or on contact
// scenes the surface height minus press_m). A trial is `iterations` passes of the path; each pass lasts
// period_s (1 + timing_variation eps_i), eps_i ~ N(0, 1) clipped to +-2 (seeded), with pause_s standing
// still between passes (paper 2's end-of-iteration rule). Or the wrench comes from outside: CAN FtWrench
// frames (source = "can") or LCM human_force_t (source = "lcm"), each held for its validity time.
// practised (default): a subject after practice (human_practice.hpp): K_h and K_hv raised by the field's
// divergence along the path, and the feedforward F_ff(progress) of feedforward_file added to f_h (learned by
// varimp_plant --practice-out over practice trials); practised = false: eq. 2 with the arm's own K_h, K_hv.
struct HumanParams {
    HumanSource source;
    double K_h_N_m, K_hv_Ns_m;  // arm stiffness and viscosity (per axis), unpractised
    bool practised;
    double cocontraction;            // practised: the field's divergence added to K_h, K_hv, times this
    std::string feedforward_file;    // practised: the learned F_ff profile ("": none yet)
    double practice_retention;       // --practice-out: fraction of the feedforward kept per trial
    double practice_rate;            // --practice-out: fraction of the feedback force learned per trial
    double practice_spread;          // --practice-out: width of its generalisation over the progress [passes]
    int practice_nodes;              // --practice-out: profile nodes per pass when none is given
    FeedforwardProfile feedforward;  // feedforward_file, read by load_scene
    double M_h_kg, B_h_Ns_m;         // the human's feedforward model of the robot
    TargetShape target;
    double size_m;        // circle radius, "8" half-width, arc radius
    double arc_span_rad;  // arc: swept angle
    double period_s;
    int iterations;
    double timing_variation, pause_s, start_s;
    double press_m;  // contact scenes: target below the surface
    unsigned seed;
    double can_timeout_ms;  // source = can: a frame holds this long
    double max_force_N;     // source = can | lcm: a larger |F| is refused (not applied)
    double max_torque_Nm;   // source = can | lcm: a larger |T| is refused
    double max_rate_hz;     // source = lcm: messages beyond this rate are refused
};

struct Scene {
    Scene();           // every key at its declared default
    std::string path;  // the file it came from ("" = defaults)
    SceneKind kind;
    double duration_s;
    double q0_rad[kMaxJoints];
    bool gravity_compensation;
    bool origin_given = false;
    double origin_m[3];  // task origin in O (else derived, see above)
    JointFrictionParams friction;
    DoorParams door;
    FieldParams field;
    ContactParams contact;
    HumanParams human;
};

// Reads path into scene (which holds the defaults for keys the file leaves out). false + message.
bool load_scene(const std::string &path, Scene &scene, std::string &error);
// Every key: table.key, type, default, range, unit and what it means (for --scene-help).
std::string scene_help();
// The resolved scene as TOML (for --check and logs).
std::string scene_toml(const Scene &scene);
const char *scene_kind_name(SceneKind k);

}  // namespace varimp
