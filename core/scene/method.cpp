#include "core/scene/method.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace cl {

namespace {
Diagnostic bad_value(const SettingValue& v, const std::string& k, const std::string& what) {
    return make_error(v.loc, fmt::format("knob '{}' = '{}': {}", k, v.text, what));
}
} // namespace

Expected<int64_t> Options::get_int(const std::string& k, int64_t fallback, int64_t min,
                                   int64_t max) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    const std::string& t = it->second.text;
    int64_t v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size())
        return bad_value(it->second, k, "expected an integer");
    if (v < min || v > max)
        return bad_value(it->second, k, fmt::format("must be in [{}, {}]", min, max));
    return v;
}

Expected<double> Options::get_double(const std::string& k, double fallback, double min,
                                     double max) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    const std::string& t = it->second.text;
    double v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v))
        return bad_value(it->second, k, "expected a finite number");
    if (v < min || v > max)
        return bad_value(it->second, k, fmt::format("must be in [{}, {}]", min, max));
    return v;
}

Expected<std::string> Options::get_choice(const std::string& k, const std::string& fallback,
                                          const std::vector<std::string>& choices) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    for (const auto& c : choices)
        if (c == it->second.text) return c;
    return bad_value(it->second, k, fmt::format("expected one of: {}", fmt::join(choices, ", ")));
}

Status check_knobs(const Method& method, const Options& options) {
    const auto knobs = method.knobs();
    for (const auto& [k, v] : options.values) {
        bool known = false;
        for (const auto& kn : knobs) known = known || kn.name == k;
        if (!known) {
            std::vector<std::string> names;
            for (const auto& kn : knobs) names.push_back(kn.name);
            return make_error(v.loc, fmt::format("method '{}' has no knob '{}' (knobs: {})",
                                                 method.name(), k, fmt::join(names, ", ")));
        }
    }
    return Ok{};
}

Status check_renderable(const Method& method, const Scene& scene, const Options& options) {
    if (Status k = check_knobs(method, options); !k) return k;
    const auto why = method.unsupported(scene);
    if (why.empty()) return Ok{};
    Diagnostic d = make_error(SourceLoc{scene.file.string(), 0, 0},
                              method.name() + " cannot render this scene: " + why.front());
    for (size_t i = 1; i < why.size(); ++i) d.notes.push_back(why[i]);
    return d;
}

} // namespace cl
