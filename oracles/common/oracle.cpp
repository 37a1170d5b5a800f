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

OracleCandidate oracle_candidate(const Oracle& oracle, const Scene& scene) {
    OracleCandidate c;
    c.name = oracle.name();
    c.unsupported = oracle.unsupported(scene);
    c.reference_for = oracle.reference_for();
    c.check_settings = [&oracle](const std::map<std::string, SettingValue>& s) {
        return oracle.check_settings(s);
    };
    return c;
}

} // namespace cl
