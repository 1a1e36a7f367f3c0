#include "app/ctrl_config.hpp"

#include <cmath>
#include <vector>

#include "app/ctrl_config_keys.hpp"  // generated from tools/varimp_tools/declared/ctrl_config.toml

namespace varimp {

const char *ctrl_mode_name(CtrlMode m)
{
    static const char *names[] = {"door", "hold", "guided", "damping"};
    return names[static_cast<int>(m)];
}

bool symmetric_psd3(const double A[9])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < i; ++j)
            if (std::fabs(A[3 * i + j] - A[3 * j + i]) > 1e-9 * (1.0 + std::fabs(A[3 * i + j]))) return false;
    // leading and all principal minors >= 0 (a 3x3 is PSD iff all its principal minors are)
    const double a = A[0], b = A[1], c = A[2], d = A[4], e = A[5], f = A[8],
                 tol = -1e-9 * (1.0 + a * a + d * d + f * f);
    return a >= 0 && d >= 0 && f >= 0 && a * d - b * b >= tol && a * f - c * c >= tol && d * f - e * e >= tol &&
           a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c) >=
               tol * (1.0 + std::fabs(a) + std::fabs(d) + std::fabs(f));
}

CtrlConfig::CtrlConfig() : supervisor{}, task{}, door{}, impedance{}, guided{}
{
    std::vector<Key> ks = ctrl_config_keys(*this);
    apply_defaults(ks);
}

bool load_ctrl_config(const std::string &path, CtrlConfig &cfg, std::string &error)
{
    std::string text;
    return read_text_file(path, text, error) && load_ctrl_config_text(text, path, cfg, error);
}

bool load_ctrl_config_text(const std::string &text, const std::string &path, CtrlConfig &cfg, std::string &error)
{
    CtrlConfig c = cfg;
    c.path = path;
    std::vector<Key> ks = ctrl_config_keys(c);
    std::vector<std::string> tables;
    if (!load_keys_text(text, path, ks, tables, error)) return false;
    if (!(c.door.tank.T_low_J < c.door.tank.T_high_J) || c.tank_T0_J < c.door.tank.T_low_J) {
        error = path + ": door.tank_T_low_J < door.tank_T0_J and door.tank_T_low_J < door.tank_T_high_J are required";
        return false;
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < i; ++j)
            if (std::fabs(c.door.Q_const[3 * i + j] - c.door.Q_const[3 * j + i]) >
                1e-9 * (1.0 + std::fabs(c.door.Q_const[3 * i + j]))) {
                error = path + ": door.case3_cds must be symmetric";
                return false;
            }
    if (!symmetric_psd3(c.K_c_N_m)) {
        error = path + ": door.K_c_N_m must be symmetric positive semi-definite";
        return false;
    }
    cfg = c;
    return true;
}

std::string ctrl_config_help()
{
    CtrlConfig c;
    return keys_help(ctrl_config_keys(c));
}

std::string ctrl_config_toml(const CtrlConfig &cfg)
{
    CtrlConfig c = cfg;
    return keys_toml(ctrl_config_keys(c), nullptr);
}

}  // namespace varimp
