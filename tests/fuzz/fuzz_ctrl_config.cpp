// libFuzzer target: the controller's TOML configuration loader (firmware/app/ctrl_config.cpp through
// toml++). Properties: a refusal names the file and leaves the configuration untouched; an accepted one
// prints back as TOML that loads again to the same text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/ctrl_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 1u << 16) return 0;
    const std::string text(reinterpret_cast<const char *>(data), size);
    varimp::CtrlConfig cfg;
    const std::string before = varimp::ctrl_config_toml(cfg);
    std::string error;
    if (!varimp::load_ctrl_config_text(text, "fuzz.toml", cfg, error)) {
        if (error.rfind("fuzz.toml", 0) != 0 || varimp::ctrl_config_toml(cfg) != before) std::abort();
        return 0;
    }
    const std::string printed = varimp::ctrl_config_toml(cfg);
    varimp::CtrlConfig again;
    if (!varimp::load_ctrl_config_text(printed, "printed.toml", again, error) ||
        varimp::ctrl_config_toml(again) != printed)
        std::abort();
    return 0;
}
