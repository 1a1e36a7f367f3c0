#include "engine.hpp"

#include <iterator>

#include "ode_engine.hpp"
#ifdef VARIMP_HAVE_MUJOCO
#include "mujoco_engine.hpp"
#endif

namespace varimp {
namespace {

constexpr const char *kEngineNames[] = {"ode", "mujoco"};  // by EngineKind

}  // namespace

bool have_mujoco()
{
#ifdef VARIMP_HAVE_MUJOCO
    return true;
#else
    return false;
#endif
}

bool engine_step_ok(double dt_s, std::string &error)
{
    if (dt_s > 0.0 && dt_s <= 0.01) return true;
    error = "plant step must be in (0, 0.01] s";
    return false;
}

std::unique_ptr<PhysicsEngine> make_engine(EngineKind kind, std::string &error)
{
    switch (kind) {
    case EngineKind::Ode: return std::make_unique<OdeEngine>();
    case EngineKind::Mujoco:
#ifdef VARIMP_HAVE_MUJOCO
        return std::make_unique<MujocoEngine>();
#else
        error = "this build has no MuJoCo engine (cmake found no mujoco wheel in the venv: see build/cmake.log)";
        return nullptr;
#endif
    }
    error = "unknown engine";
    return nullptr;
}

bool parse_engine(const std::string &name, EngineKind &kind)
{
    for (int i = 0; i < static_cast<int>(std::size(kEngineNames)); ++i)
        if (name == kEngineNames[i]) {
            kind = static_cast<EngineKind>(i);
            return true;
        }
    return false;
}

const char *engine_name(EngineKind kind) { return kEngineNames[static_cast<int>(kind)]; }

}  // namespace varimp
