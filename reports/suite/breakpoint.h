#pragma once
/// Break-point sweeps ([[check.breakpoint]], core/scene/scene.h BreakpointSpec): one stiffness
/// parameter walked toward its limit, the error of every method and oracle at each value, and
/// the break point, the first value whose error exceeds the sweep's tolerance. A break point is
/// information (float32 parts are expected to break somewhere); only an expect_break entry
/// makes a verdict, and it fails only when its subject breaks earlier than declared.

#include "core/image/image.h"
#include "core/scene/scene.h"
#include "reports/suite/results.h"

#include <nlohmann/json_fwd.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cl {

class Method;

/// The scene at value `index` of the sweep. For a closed-form sweep its [[check.probe]]s are the
/// sweep's probes at that value (rel_tol the sweep's tolerance), so check_probes judges them.
Scene breakpoint_scene(const Scene& scene, const BreakpointSpec& spec, size_t index);

/// Whether an error is beyond the tolerance; NaN is (a number that is not one never holds).
bool exceeds(double error, double tolerance, bool is_min);

/// The first index whose error exceeds the tolerance, walking the values in order; none when
/// every value holds.
std::optional<size_t> break_index(const std::vector<double>& errors, double tolerance, bool is_min);

/// The record of a sweep before anything renders: its values, truth and tolerance.
BreakpointRecord breakpoint_record(const BreakpointSpec& spec);

/// Renders the scene at one value (a method's or an oracle's render), or the error.
using SweepRender = std::function<Expected<Image>(const Scene&)>;

/// One subject's curve: `render` at every value, each image judged against the probes' closed
/// form or, for an invariance sweep, against `base` (the subject's image of the unmodified
/// scene) with the tolerance's metric; then its break point. With `render_float` (a method
/// with a `precision` knob, at float) also the float - double difference at every value: the
/// same metric of the float image against the double one (probe_rel: at the probes).
BreakpointCurve sweep_curve(const Scene& scene, const BreakpointSpec& spec,
                            const std::string& subject, bool is_oracle, const Image& base,
                            const SweepRender& render, const SweepRender* render_float = nullptr);

/// Whether a method declares the `precision` knob (core/scene/knob.h precision_knob).
bool has_precision_knob(const Method& method);

/// The scene with [check.settings.METHOD] precision = "float" (the method's float32 switch).
Scene at_float(const Scene& scene, const std::string& method);

/// Fills float_minus_double of each probe record (one method's, in the order check_probes
/// gave them for `scene`) from that method's float image, or float_note with why not.
void set_float_differences(const Scene& scene, const Image& double_image,
                           const Expected<Image>& float_image, std::vector<ProbeRecord>& probes);

/// The verdict of one expect_break entry (a comparison of kind "breakpoint"): pass when the
/// break point lies in the bracket (or, for "holds", there is none), fail when it comes earlier
/// (a regression), warn when it comes later or never (an improvement: narrow the bracket), n.a.
/// when the subject did not run (`curve` null), error when the render at the break failed.
ComparisonRecord expect_break_verdict(const BreakpointRecord& record, const BreakpointCurve* curve,
                                      const ExpectedBreak& expected);

/// The plotted x of a value: 1 - albedo for albedo (the limit is 1), 90 - angle for
/// light-angle (the limit is grazing), the value itself otherwise; with its axis label.
double plot_x(const std::string& parameter, double value);
std::string plot_x_label(const std::string& parameter);

/// The report's figure of a sweep: a log-log plot of error against the parameter, one curve per
/// subject and the tolerance as a dashed line, a table of every error with the expected value
/// per value, and each subject's break point.
std::string breakpoint_html(const std::string& scene, const BreakpointRecord& record);

/// results.json form: {scene, name, parameter, values, tolerance, per subject: {errors,
/// break_point or null}}.
nlohmann::json breakpoint_json(const std::string& scene, const BreakpointRecord& record);

} // namespace cl
