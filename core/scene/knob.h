#pragma once
/// Knob declarations: each knob of a method is declared once, typed (name, type, range or
/// choices, default, help, unit, and whether raising it buys accuracy at a cost), and everything
/// else derives from that one declaration: Method::knobs(), parsing and validation (check_knobs,
/// at the value's location), the default, the settings echo of a render, the OpenGL oracle's
/// reading of raster's knobs and study's axis types.
///
/// A method declares its knobs with the factories below and reads them in render() as
///   Expected<KnobValues> k = knob_values(*this, options);   // parsed and validated
///   k->integer("samples"), k->choice("shading"), k->boolean("wireframe"), k->is_word("bounces")
///   echo_knobs(*k, res.settings);                            // every knob as it was used
///
/// Legacy path: a knob declared the old way ({name, default, help[, kind]}) has type `text`: it
/// is checked by name only and the method parses it itself with Options::get_int/get_double/
/// get_choice (radiosity and pathtrace until they are converted).

#include "core/base/diagnostics.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cl {

class Method;
class Options;
struct SettingValue;

/// What a knob's value means to the limits of the scene format (core/scene/limits.h).
enum class KnobKind {
    plain,
    pixel_samples, ///< samples per pixel: pixels x value is bounded by k_max_pixel_samples
};

/// The type of a knob's value.
enum class KnobType {
    text,    ///< legacy: undeclared, checked by name only, parsed by the method (Options::get_*)
    integer, ///< a whole number in [min, max], or the knob's word when it has one
    real,    ///< a finite number in [min, max]
    choice,  ///< one of `choices`
    boolean, ///< on or off (true / false are accepted as spellings of them)
};

/// A knob's declaration (its name is CLI contract: --set, [check.settings]). Make one with the
/// factories; aggregate initialisation {name, default, help, kind} is the legacy `text` knob.
struct Knob {
    std::string name;
    std::string default_value; ///< as text: parsed by this declaration like any given value
    std::string help;
    KnobKind kind = KnobKind::plain;
    KnobType type = KnobType::text;
    /// integer and real: the closed range. Integers are held exactly: every knob's bound is
    /// below 2^53, the largest integer a double holds without rounding.
    double min = 0;
    double max = 0;
    std::vector<std::string> choices; ///< choice: the accepted values, in help order
    /// integer or real: a word accepted besides numbers, a value of its own (is_word), never a magic
    /// number: "all" (bounces: unlimited), "scene" (samples: image.samples). Empty: none.
    std::string word;
    std::string unit;       ///< e.g. "texels", "samples per pixel"; empty when unitless
    bool cost_axis = false; ///< numeric: raising it buys accuracy at a cost (study's axes)

    static Knob integer(std::string name, int64_t min, int64_t max, std::string default_value,
                        std::string help);
    static Knob real(std::string name, double min, double max, std::string default_value,
                     std::string help);
    static Knob choice(std::string name, std::vector<std::string> choices,
                       std::string default_value, std::string help);
    static Knob boolean(std::string name, bool default_value, std::string help);

    /// Copies with one more property (declarations read as one expression).
    Knob or_word(std::string w) const;
    Knob with_unit(std::string u) const;
    Knob costly() const;    ///< cost_axis = true
    Knob per_pixel() const; ///< kind = pixel_samples

    bool numeric() const { return type == KnobType::integer || type == KnobType::real; }
    bool categorical() const { return type == KnobType::choice || type == KnobType::boolean; }
};

/// One knob's parsed, validated value.
struct KnobValue {
    KnobType type = KnobType::text;
    std::string text;     ///< canonical text: what the settings echo shows
    int64_t integer = 0;  ///< integer (not the word)
    double real = 0;      ///< real
    bool boolean = false; ///< boolean
    bool is_word = false; ///< integer or real: the knob's word was given ("all", "scene")
    bool given = false;   ///< set by the options, not the default
};

/// Every knob of a method, parsed. Reading a knob under the wrong type or an undeclared name is
/// a programming error (std::logic_error), never a property of the input.
class KnobValues {
  public:
    const KnobValue& at(const std::string& name) const;
    int64_t integer(const std::string& name) const; ///< integer, not its word
    double real(const std::string& name) const;
    const std::string& choice(const std::string& name) const;
    bool boolean(const std::string& name) const;
    bool is_word(const std::string& name) const;            ///< numeric knob given its word
    const std::string& text(const std::string& name) const; ///< any knob's canonical text
    const std::map<std::string, KnobValue>& all() const { return m_values; }
    void set(const std::string& name, KnobValue v) { m_values[name] = std::move(v); }

  private:
    const KnobValue& typed(const std::string& name, KnobType type) const;
    std::map<std::string, KnobValue> m_values;
};

/// Parses one value under its declaration; bad_input at `value.loc` as
/// "METHOD knob NAME = 'TEXT': expected an integer in 1..256 or 'scene'".
Expected<KnobValue> parse_knob(const std::string& method, const Knob& knob,
                               const SettingValue& value);

/// Every declared knob from `options` (a given value) or its default. A name that is not
/// declared is bad_input at its location ("method 'M' has no knob 'K' (knobs: ...)").
Expected<KnobValues> parse_knobs(const std::string& method, const std::vector<Knob>& knobs,
                                 const Options& options);

/// parse_knobs with the method's own name and declarations.
Expected<KnobValues> knob_values(const Method& method, const Options& options);

/// Fills settings[name] with each knob's canonical text (legacy `text` knobs as given).
void echo_knobs(const KnobValues& values, std::map<std::string, std::string>& settings);

/// The `precision` knob every method with a float32 switch declares (core/math/precision.h):
/// "double" (the default, the arithmetic the goldens were accepted with) or "float". `what` says
/// which of the method's steps it changes.
Knob precision_knob(const std::string& what);

/// The declaration named `name` in `knobs`, or nullptr.
const Knob* find_knob(const std::vector<Knob>& knobs, const std::string& name);

/// One line per knob for help output: "name = default  (type: range)  help [unit]".
std::string describe_knob(const Knob& knob);

} // namespace cl
