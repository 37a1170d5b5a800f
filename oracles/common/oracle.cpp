#include "oracles/common/oracle.h"

#include <fmt/format.h>

namespace cl {

const char* quality_name(Quality q) {
    return q == Quality::ci ? "ci" : "full";
}

Status Oracle::check_settings(const std::map<std::string, SettingValue>& settings) const {
    if (settings.empty()) return Ok{};
    const auto& [key, value] = *settings.begin();
    return make_error(value.loc,
                      fmt::format("[check.settings.{}]: unknown setting '{}' (oracle '{}' "
                                  "takes no settings)",
                                  name(), key, name()));
}

std::string Oracle::ambient_occlusion_unsupported() const {
    return fmt::format("the scene asks for ambient occlusion ([ambient_occlusion]); oracle '{}' "
                       "renders radiance only",
                       name());
}

std::vector<std::string> oracle_unsupported(const Oracle& oracle, const Scene& scene) {
    std::vector<std::string> why;
    if (scene.ambient_occlusion)
        if (std::string r = oracle.ambient_occlusion_unsupported(); !r.empty())
            why.push_back(std::move(r));
    for (auto& r : oracle.unsupported(scene))
        why.push_back(std::move(r));
    return why;
}

OracleCandidate oracle_candidate(const Oracle& oracle, const Scene& scene) {
    OracleCandidate c;
    c.name = oracle.name();
    c.unsupported = oracle_unsupported(oracle, scene);
    c.reference_for = oracle.reference_for();
    c.check_settings = [&oracle](const std::map<std::string, SettingValue>& s) {
        return oracle.check_settings(s);
    };
    return c;
}

} // namespace cl
