// The crosslight command line (ARCHITECTURE.md "Command line"). Exit codes: 0 success / all pass,
// 1 a comparison or probe failed, 2 bad input (file:line:col: error: ...), 3 an external tool
// failed or timed out. --json prints one JSON object on stdout; human text goes to stderr.

#include "core/base/parallel.h"
#include "oracles/common/cache.h"
#include "oracles/common/process.h"
#include "reports/cli/cache_command.h"
#include "reports/cli/commands.h"
#include "reports/suite/external.h"
#include "reports/suite/outputs.h"
#include "reports/suite/registry.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>

namespace {

/// A number that is finite: NaN compares false with everything, so a NaN limit or timeout would
/// silently mean "never".
const CLI::Validator k_finite(
    [](std::string& text) {
        try {
            size_t used = 0;
            if (std::isfinite(std::stod(text, &used)) && used == text.size()) return std::string();
        } catch (const std::exception&) {
        }
        return "must be a finite number, got '" + cl::terminal_safe(text) + "'";
    },
    "FINITE");

/// The options before the verb.
struct GlobalArgs {
    int threads = 0;
    std::string cache_dir;
    bool no_cache = false;
    double timeout = 0.0;
    std::string renderers;
};

void add_global_options(CLI::App& app, GlobalArgs& o) {
    app.add_option("--threads", o.threads, "worker threads (0 = all cores; 1 = single-thread path)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--cache", o.cache_dir,
                   "reference cache folder (default: $CROSSLIGHT_CACHE, else ~/.cache/crosslight)");
    app.add_flag("--no-cache", o.no_cache, "render every reference anew and store nothing");
    app.add_option("--timeout", o.timeout,
                   "seconds before an external tool is killed (default: per quality)")
        ->check(CLI::PositiveNumber & k_finite);
    app.add_option("--renderers", o.renderers,
                   "TOML file declaring external renderers as methods (README: external "
                   "renderers)");
}

/// The options several verbs share, each defined once: the scene file, --json and --quality.
void add_scene_argument(CLI::App* verb, cl::CommandArgs& a) {
    verb->add_option("scene", a.scene, "scene file")->required();
}

void add_json_flag(CLI::App* verb, cl::CommandArgs& a) {
    verb->add_flag("--json", a.json, "print one JSON object on stdout");
}

void add_quality_option(CLI::App* verb, cl::CommandArgs& a, const std::string& help) {
    verb->add_option("--quality", a.quality, help)->check(CLI::IsMember({"ci", "full"}));
}

/// `render`: one of our methods on a scene.
CLI::App* add_render_command(CLI::App& app, cl::CommandArgs& a) {
    auto* render = app.add_subcommand("render", "render a scene with one of our methods");
    add_scene_argument(render, a);
    render->add_option("--method,-m", a.method, "method (raytrace, pathtrace, raster, radiosity)")
        ->required();
    render->add_option("--set", a.sets, "knob=value (repeatable)");
    render->add_option("-o,--output", a.output, "output EXR")->required();
    render->add_option("--aov-dir", a.aov_dir, "also write each AOV as DIR/NAME.exr");
    add_json_flag(render, a);
    return render;
}

/// `reference`: an oracle on a scene.
CLI::App* add_reference_command(CLI::App& app, cl::CommandArgs& a) {
    auto* reference = app.add_subcommand("reference", "render a scene with an oracle");
    add_scene_argument(reference, a);
    reference->add_option("--oracle", a.oracle, "oracle name")->required();
    add_quality_option(reference, a, "ci | full");
    reference->add_flag("--refresh", a.refresh, "re-render even if a cached reference exists");
    reference->add_option("-o,--output", a.output, "output EXR")->required();
    add_json_flag(reference, a);
    return reference;
}

/// `compare`: two images, optionally judged.
CLI::App* add_compare_command(CLI::App& app, cl::CommandArgs& a) {
    auto* compare = app.add_subcommand("compare", "compare two images (test, reference)");
    compare->add_option("a", a.image_a, "test image")->required();
    compare->add_option("b", a.image_b, "reference image")->required();
    compare->add_option("--mask", a.mask, "1-channel mask image: compare where > 0.5");
    compare->add_option("--metric", a.metric, "metric to judge (with --max or --min)");
    compare->add_option("--max", a.max_value, "fail (exit 1) when the metric is above")
        ->check(k_finite);
    compare->add_option("--min", a.min_value, "fail (exit 1) when the metric is below")
        ->check(k_finite);
    compare->add_option("--maps", a.maps_dir,
                        "write per-pixel metric maps (EXR) and heatmaps (PNG) here");
    add_json_flag(compare, a);
    return compare;
}

/// `plan`: what a scene needs.
CLI::App* add_plan_command(CLI::App& app, cl::CommandArgs& a) {
    auto* plan =
        app.add_subcommand("plan", "print what a scene needs: methods, oracles, passes, reasons");
    add_scene_argument(plan, a);
    add_json_flag(plan, a);
    return plan;
}

/// `export`: the scene as an oracle receives it.
CLI::App* add_export_command(CLI::App& app, cl::CommandArgs& a) {
    auto* exp = app.add_subcommand("export", "write the scene as an oracle would receive it");
    add_scene_argument(exp, a);
    exp->add_option("--to", a.export_to, "json | povray | blender")
        ->required()
        ->check(CLI::IsMember({"json", "povray", "blender"}));
    exp->add_option("-o,--output", a.output, "output file")->required();
    add_quality_option(exp, a, "ci | full (sampling settings in the Blender description)");
    return exp;
}

/// `validate`: the suite.
CLI::App* add_validate_command(CLI::App& app, cl::CommandArgs& a) {
    auto* validate = app.add_subcommand("validate", "run the suite: scenes x methods x oracles");
    validate->add_option("inputs", a.inputs, "scene files or folders (default: scenes)");
    add_quality_option(validate, a, "ci | full");
    validate->add_option("--out", a.out_dir, "report folder (default: report)");
    validate->add_option("--junit", a.junit, "also write JUnit XML here");
    validate->add_option("--history", a.history, "SQLite history file (default: history.sqlite)");
    validate
        ->add_option("-j,--jobs", a.jobs, "cells at once, at most --threads (default: --threads)")
        ->check(CLI::NonNegativeNumber);
    validate->add_flag("--no-progress", a.no_progress, "no progress bar");
    validate->add_flag("--refresh", a.refresh, "re-render references even when cached");
    validate->add_option("--shard", a.shard,
                         "I/N: only shard I of N (whole scenes, balanced by --history's run "
                         "times when given); writes no history: `crosslight merge` does");
    return validate;
}

/// `merge`: the shard reports of one run as one report.
CLI::App* add_merge_command(CLI::App& app, cl::CommandArgs& a) {
    auto* merge = app.add_subcommand(
        "merge",
        "merge the reports of validate --shard 1/N .. N/N into one report and history run");
    merge->add_option("shards", a.inputs, "the shards' report folders")->required();
    merge->add_option("--out", a.out_dir, "report folder (default: report)");
    merge->add_option("--junit", a.junit, "also write JUnit XML here");
    merge->add_option("--history", a.history, "SQLite history file (default: history.sqlite)");
    return merge;
}

/// `study`: a knob swept, error against run time.
CLI::App* add_study_command(CLI::App& app, cl::CommandArgs& a) {
    auto* study = app.add_subcommand("study", "sweep a knob: error against run time");
    add_scene_argument(study, a);
    auto* study_method =
        study->add_option("--method,-m", a.method, "the method whose knobs are swept");
    auto* study_oracle =
        study->add_option("--oracle", a.oracle,
                          "instead of --method: an oracle whose settings are swept (fresh "
                          "renders, timed by the tool's own render clock)");
    study_method->excludes(study_oracle);
    add_quality_option(study, a, "ci | full: the quality an oracle renders at (default ci)");
    study->add_option("--sweep", a.sweeps, "knob=v1,v2,... (repeatable: the product is swept)")
        ->required();
    study->add_option("--set", a.sets, "fixed knob=value (repeatable)");
    study->add_option(
        "--truth-set", a.truth_sets,
        "the truth is the method itself with these knob=value on top (repeatable; e.g. samples=256 "
        "for a supersampled reference)");
    study->add_option("--repeat", a.repeat, "timed runs per point and seed (default 3)")
        ->check(CLI::Range(1, 100));
    study->add_option("--seeds", a.seeds, "seeds per point for a stochastic method (default 3)")
        ->check(CLI::Range(1, 100));
    study->add_option("--out", a.out_dir, "output folder (default: study)");
    add_json_flag(study, a);
    return study;
}

/// `methods`: our methods and their knobs.
CLI::App* add_methods_command(CLI::App& app, cl::CommandArgs& a) {
    auto* methods = app.add_subcommand(
        "methods", "list our methods and their knobs (type, range, default, help)");
    methods->add_option("method", a.method, "only this method");
    add_json_flag(methods, a);
    return methods;
}

/// `accept`: outputs promoted to goldens.
CLI::App* add_accept_command(CLI::App& app, cl::CommandArgs& a) {
    auto* accept = app.add_subcommand("accept", "promote current outputs to regression goldens");
    accept->add_option("scenes", a.inputs, "scene files (default: every scene in the last report)");
    accept->add_flag("--all", a.all,
                     "accept passing ones too, not only failing or missing goldens");
    accept->add_option("--report", a.out_dir,
                       "report folder to take outputs from (default: report)");
    return accept;
}

/// The renderers of a --renderers file as methods; a name that is already a method or an
/// oracle is bad input at its table.
cl::Status add_external_methods(cl::Registry& registry, const std::string& file) {
    auto specs = cl::load_renderers(file);
    if (!specs) return specs.error();
    for (cl::ExternalRendererSpec& spec : *specs) {
        if (registry.method(spec.name) || registry.oracle(spec.name))
            return cl::make_error(spec.where, "renderer '" + spec.name +
                                                  "' has the name of a method or oracle of "
                                                  "crosslight: name it otherwise");
        registry.methods.push_back(cl::make_external_method(std::move(spec), registry.config));
    }
    return cl::Ok{};
}

CLI::App* add_history_command(CLI::App& app, cl::CommandArgs& a) {
    CLI::App* history = app.add_subcommand(
        "history", "each comparison's values over the last runs of the history (read only)");
    history->add_option("--history", a.history, "SQLite history file (default: history.sqlite)");
    // 1000 runs: about three years of nightlies, and a bound on what one read loads.
    history->add_option("--last", a.last, "runs shown, newest last (default 10)")
        ->check(CLI::Range(1, 1000));
    add_json_flag(history, a);
    history->add_option("--record-bench", a.record_bench,
                        "append the ratios of a saved cl_bench summary as one run (instead of "
                        "reading)");
    return history;
}

/// Paths and names travel into JSON, HTML and the history, which carry UTF-8 only.
bool arguments_are_utf8(int argc, char** argv) {
    for (int i = 1; i < argc; ++i)
        if (!cl::is_valid_utf8(argv[i])) {
            std::fprintf(stderr, "crosslight: error: argument %d is not valid UTF-8: '%s'\n", i,
                         cl::terminal_safe(argv[i]).c_str());
            return false;
        }
    return true;
}

} // namespace

int main(int argc, char** argv) {
    using namespace cl;
    install_interrupt_handling(); // before any thread: they all inherit the blocked signals
    if (!arguments_are_utf8(argc, argv)) return 2;
    CLI::App app{"crosslight: a test-oracle suite that cross-checks renderers"};
    app.require_subcommand(1);
    app.set_version_flag("--version", CROSSLIGHT_VERSION);
    GlobalArgs g;
    add_global_options(app, g);
    CommandArgs a;
    std::string command_line;
    for (int i = 0; i < argc; ++i)
        command_line += (i ? " " : "") + std::string(argv[i]);
    a.command_line = command_line;

    CLI::App* render = add_render_command(app, a);
    CLI::App* reference = add_reference_command(app, a);
    CLI::App* compare = add_compare_command(app, a);
    CLI::App* plan = add_plan_command(app, a);
    CLI::App* exp = add_export_command(app, a);
    CLI::App* validate = add_validate_command(app, a);
    CLI::App* study = add_study_command(app, a);
    CLI::App* methods = add_methods_command(app, a);
    CLI::App* accept = add_accept_command(app, a);
    CLI::App* merge = add_merge_command(app, a);

    CLI::App* history = add_history_command(app, a);

    CacheCommandArgs cache_args;
    add_cache_command(app, cache_args);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "crosslight: error: %s\n", terminal_safe(e.what()).c_str());
        return 2; // bad input, whatever CLI11's own code would be
    }
    set_thread_count(g.threads);
    OracleConfig config;
    config.cache_root = g.no_cache ? std::filesystem::path()
                                   : (g.cache_dir.empty() ? ReferenceCache::default_root()
                                                          : std::filesystem::path(g.cache_dir));
    config.refresh = a.refresh;
    config.timeout_seconds = g.timeout;
    if (std::optional<int> rc = run_cache_command(cache_args, config.cache_root)) return *rc;
    Registry registry = make_registry(config);
    if (!g.renderers.empty())
        if (Status s = add_external_methods(registry, g.renderers); !s) return fail_with(s.error());
    if (*render) return cmd_render(registry, a);
    if (*reference) return cmd_reference(registry, a);
    if (*compare) return cmd_compare(a);
    if (*plan) return cmd_plan(registry, a);
    if (*exp) return cmd_export(a);
    if (*validate) return cmd_validate(registry, a);
    if (*merge) return cmd_merge(a);
    if (*study) return cmd_study(registry, a);
    if (*accept) return cmd_accept(a);
    if (*methods) return cmd_methods(registry, a);
    if (*history) return cmd_history(a);
    return 2;
}
