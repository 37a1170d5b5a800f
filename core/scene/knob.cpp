#include "core/scene/knob.h"

#include "core/scene/method.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace cl {

Knob Knob::integer(std::string name, int64_t min, int64_t max, std::string default_value,
                   std::string help) {
    Knob k{std::move(name), std::move(default_value), std::move(help)};
    k.type = KnobType::integer;
    k.min = double(min);
    k.max = double(max);
    return k;
}

Knob Knob::real(std::string name, double min, double max, std::string default_value,
                std::string help) {
    Knob k{std::move(name), std::move(default_value), std::move(help)};
    k.type = KnobType::real;
    k.min = min;
    k.max = max;
    return k;
}

Knob Knob::choice(std::string name, std::vector<std::string> choices, std::string default_value,
                  std::string help) {
    Knob k{std::move(name), std::move(default_value), std::move(help)};
    k.type = KnobType::choice;
    k.choices = std::move(choices);
    return k;
}

Knob Knob::boolean(std::string name, bool default_value, std::string help) {
    Knob k{std::move(name), default_value ? "on" : "off", std::move(help)};
    k.type = KnobType::boolean;
    return k;
}

Knob Knob::or_word(std::string w) const {
    Knob k = *this;
    k.word = std::move(w);
    return k;
}

Knob Knob::with_unit(std::string u) const {
    Knob k = *this;
    k.unit = std::move(u);
    return k;
}

Knob Knob::costly() const {
    Knob k = *this;
    k.cost_axis = true;
    return k;
}

Knob Knob::per_pixel() const {
    Knob k = *this;
    k.kind = KnobKind::pixel_samples;
    return k;
}

Knob precision_knob(const std::string& what) {
    return Knob::choice("precision", {"double", "float"}, "double",
                        "arithmetic of " + what +
                            ": double, or float to measure what double buys (issue 12)");
}

namespace {

/// What a value of the knob must look like, for messages and help.
std::string expectation(const Knob& k) {
    switch (k.type) {
    case KnobType::integer: {
        std::string s = fmt::format("an integer in {}..{}", int64_t(k.min), int64_t(k.max));
        return k.word.empty() ? s : s + " or '" + k.word + "'";
    }
    case KnobType::real:
        return fmt::format("a number in {}..{}", k.min, k.max);
    case KnobType::choice:
        return fmt::format("one of {}", fmt::join(k.choices, ", "));
    case KnobType::boolean:
        return "on or off";
    case KnobType::text:
        break;
    }
    return "any text (parsed by the method)";
}

/// The knob's word ("all", "scene") as a value of its own; false when `t` is not it.
bool parse_word(const Knob& k, const std::string& t, KnobValue& out) {
    if (k.word.empty() || t != k.word) return false;
    out.is_word = true;
    out.text = t;
    return true;
}

bool parse_integer(const Knob& k, const std::string& t, KnobValue& out) {
    if (parse_word(k, t, out)) return true;
    int64_t v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size()) return false;
    // The bounds are exact integers in a double (knob.h), so the comparison is exact too.
    if (double(v) < k.min || double(v) > k.max) return false;
    out.integer = v;
    out.text = fmt::format("{}", v);
    return true;
}

bool parse_real(const Knob& k, const std::string& t, KnobValue& out) {
    if (parse_word(k, t, out)) return true;
    double v = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v)) return false;
    if (v < k.min || v > k.max) return false;
    out.real = v;
    out.text = fmt::format("{}", v);
    return true;
}

bool parse_boolean(const std::string& t, KnobValue& out) {
    if (t != "on" && t != "off" && t != "true" && t != "false") return false;
    out.boolean = t == "on" || t == "true";
    out.text = out.boolean ? "on" : "off";
    return true;
}

bool parse_value(const Knob& k, const std::string& t, KnobValue& out) {
    switch (k.type) {
    case KnobType::integer:
        return parse_integer(k, t, out);
    case KnobType::real:
        return parse_real(k, t, out);
    case KnobType::choice:
        for (const auto& c : k.choices)
            if (c == t) {
                out.text = t;
                return true;
            }
        return false;
    case KnobType::boolean:
        return parse_boolean(t, out);
    case KnobType::text:
        out.text = t;
        return true;
    }
    return false;
}

} // namespace

Expected<KnobValue> parse_knob(const std::string& method, const Knob& knob,
                               const SettingValue& value) {
    KnobValue out;
    out.type = knob.type;
    if (parse_value(knob, value.text, out)) return out;
    return make_error(value.loc, fmt::format("{} knob {} = '{}': expected {}", method, knob.name,
                                             value.text, expectation(knob)));
}

const Knob* find_knob(const std::vector<Knob>& knobs, const std::string& name) {
    for (const Knob& k : knobs)
        if (k.name == name) return &k;
    return nullptr;
}

Expected<KnobValues> parse_knobs(const std::string& method, const std::vector<Knob>& knobs,
                                 const Options& options) {
    for (const auto& [name, v] : options.values)
        if (!find_knob(knobs, name)) {
            std::vector<std::string> names;
            for (const auto& k : knobs)
                names.push_back(k.name);
            return make_error(v.loc, fmt::format("method '{}' has no knob '{}' (knobs: {})", method,
                                                 name, fmt::join(names, ", ")));
        }
    KnobValues out;
    for (const Knob& k : knobs) {
        const auto it = options.values.find(k.name);
        const bool given = it != options.values.end();
        Expected<KnobValue> v =
            parse_knob(method, k, given ? it->second : SettingValue{k.default_value, {}});
        if (!v) return v.error();
        v->given = given;
        out.set(k.name, std::move(*v));
    }
    return out;
}

Expected<KnobValues> knob_values(const Method& method, const Options& options) {
    return parse_knobs(method.name(), method.knobs(), options);
}

void echo_knobs(const KnobValues& values, std::map<std::string, std::string>& settings) {
    for (const auto& [name, v] : values.all())
        settings[name] = v.text;
}

std::string describe_knob(const Knob& k) {
    std::string s = fmt::format("{} = {}", k.name, k.default_value);
    if (k.type != KnobType::text) s += fmt::format("  ({})", expectation(k));
    s += "  " + k.help;
    if (!k.unit.empty()) s += " [" + k.unit + "]";
    if (k.cost_axis) s += " (more is more accurate, and costs more)";
    return s;
}

const KnobValue& KnobValues::at(const std::string& name) const {
    const auto it = m_values.find(name);
    if (it == m_values.end()) throw std::logic_error("knob '" + name + "' is not declared");
    return it->second;
}

const KnobValue& KnobValues::typed(const std::string& name, KnobType type) const {
    const KnobValue& v = at(name);
    if (v.type != type) throw std::logic_error("knob '" + name + "' read under the wrong type");
    return v;
}

int64_t KnobValues::integer(const std::string& name) const {
    const KnobValue& v = typed(name, KnobType::integer);
    if (v.is_word) throw std::logic_error("knob '" + name + "' is its word: test is_word first");
    return v.integer;
}

double KnobValues::real(const std::string& name) const {
    const KnobValue& v = typed(name, KnobType::real);
    if (v.is_word) throw std::logic_error("knob '" + name + "' is its word: test is_word first");
    return v.real;
}

const std::string& KnobValues::choice(const std::string& name) const {
    return typed(name, KnobType::choice).text;
}

bool KnobValues::boolean(const std::string& name) const {
    return typed(name, KnobType::boolean).boolean;
}

bool KnobValues::is_word(const std::string& name) const {
    const KnobValue& v = at(name);
    if (v.type != KnobType::integer && v.type != KnobType::real)
        throw std::logic_error("knob '" + name + "' is not numeric: it has no word");
    return v.is_word;
}

const std::string& KnobValues::text(const std::string& name) const {
    return at(name).text;
}

} // namespace cl
