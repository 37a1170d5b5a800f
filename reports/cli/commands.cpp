#include "reports/cli/commands.h"

#include "core/base/timing.h"
#include "core/image/image_io.h"
#include "core/scene/loader.h"
#include "core/scene/planner.h"
#include "oracles/blender/blender.h"
#include "oracles/common/cache.h"
#include "oracles/common/scene_json.h"
#include "oracles/common/textures.h"
#include "oracles/povray/povray.h"
#include "oracles/povray/sdl.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/history.h"
#include "reports/suite/outputs.h"
#include "reports/suite/study.h"
#include "reports/suite/suite.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// JSON for stdout; a string that is not UTF-8 is replaced, never a crash after the work.
void print_json(const json& j) {
    std::printf("%s\n", j.dump(2, ' ', false, json::error_handler_t::replace).c_str());
}

/// A knob named twice is a mistake to point out, not "the last one wins".
Status check_unique_knobs(const std::vector<std::string>& assignments, const std::string& flag) {
    std::set<std::string> seen;
    for (const std::string& kv : assignments) {
        const std::string knob = kv.substr(0, kv.find('='));
        if (!seen.insert(knob).second)
            return make_error(
                SourceLoc{"<command line>", 0, 0},
                fmt::format("{} gives knob '{}' more than once: give each knob once", flag, knob));
    }
    return Ok{};
}

Expected<Plan> plan_for(const Registry& registry, const Scene& scene) {
    return make_plan(scene, registry.method_list(), registry.candidates(scene));
}

/// A method that exists and can render the scene, or the diagnostic saying why not.
Expected<const Method*> usable_method(const Registry& registry, const Scene& scene,
                                      const std::string& name) {
    const Method* m = registry.method(name);
    if (!m)
        return make_error(SourceLoc{"<command line>", 0, 0},
                          fmt::format("unknown method '{}' (methods: {})", name,
                                      fmt::join(registry.method_names(), ", ")));
    const auto reasons = m->unsupported(scene);
    if (!reasons.empty())
        return make_error(SourceLoc{scene.file.string(), 0, 0},
                          fmt::format("method '{}' cannot render scene '{}': {}", name, scene.name,
                                      fmt::join(reasons, "; ")));
    return m;
}

/// The AOVs of a render as DIR/NAME.exr, written into a staging folder; the caller commits it.
Expected<std::vector<std::string>> stage_aovs(const StagedFolder& staging,
                                              const std::string& shown_dir,
                                              const std::map<std::string, Image>& aovs) {
    std::vector<std::string> files;
    for (const auto& [name, img] : aovs) {
        std::string safe = name;
        for (char& c : safe)
            if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
        if (Status s = write_image((staging.path() / (safe + ".exr")).string(), img); !s)
            return s.error();
        files.push_back((fs::path(shown_dir) / (safe + ".exr")).string());
    }
    return files;
}

/// Per-pixel metric maps (EXR) and heatmaps (PNG), written into a staging folder.
Status stage_maps(const StagedFolder& staging, const Comparison& c) {
    for (const auto& [name, map] : c.maps) {
        if (Status s = write_image((staging.path() / (name + ".exr")).string(), map); !s) return s;
        double vmax = 0.0;
        for (float v : map.data())
            vmax = std::isfinite(v) ? std::max(vmax, double(v)) : vmax;
        if (Status s = write_image((staging.path() / (name + ".png")).string(),
                                   heatmap(map, vmax > 0 ? vmax : 1.0));
            !s)
            return s;
    }
    return Ok{};
}

/// render's lines on stderr: what was rendered, non-finite values, warnings, each probe.
void print_render_summary(const Scene& scene, const CommandArgs& a, const RenderResult& r,
                          const std::vector<ProbeRecord>& probes) {
    const int64_t nans = r.image.nan_count(), infs = r.image.inf_count();
    print_error(fmt::format("{}: {} {}x{} in {:.3f} s (cpu {:.3f} s) -> {}\n", scene.name, a.method,
                            r.image.width(), r.image.height(), r.wall_seconds, r.cpu_seconds,
                            a.output));
    if (nans || infs)
        std::fprintf(stderr, "  non-finite values: %lld NaN, %lld Inf (kept, not hidden)\n",
                     (long long)nans, (long long)infs);
    for (const auto& w : r.warnings)
        std::fprintf(stderr, "  warning: %s\n", w.c_str());
    for (const auto& p : probes)
        std::fprintf(stderr,
                     "  probe (%d, %d): %s got %.7g %.7g %.7g expected %.7g %.7g %.7g (worst rel "
                     "%.3g, tol %.3g)\n",
                     p.x, p.y, p.pass ? "pass" : "FAIL", p.got[0], p.got[1], p.got[2],
                     p.expected[0], p.expected[1], p.expected[2], p.worst_rel, p.rel_tol);
}

/// render --json: the render, its counters, AOV files and probes.
json render_json(const Scene& scene, const CommandArgs& a, const RenderResult& r,
                 const std::vector<ProbeRecord>& probes, const std::vector<std::string>& aov_files,
                 int failed) {
    const int64_t nans = r.image.nan_count(), infs = r.image.inf_count();
    json j;
    j["scene"] = scene.name;
    j["method"] = a.method;
    j["output"] = a.output;
    j["wall_seconds"] = r.wall_seconds;
    j["cpu_seconds"] = r.cpu_seconds;
    j["width"] = r.image.width();
    j["height"] = r.image.height();
    j["nan_values"] = nans;
    j["inf_values"] = infs;
    j["settings"] = r.settings;
    json counters = json::object();
    for (const auto& [k, v] : r.counters)
        counters[k] = json_number(v);
    j["counters"] = counters;
    j["warnings"] = r.warnings;
    j["aovs"] = aov_files;
    json jp = json::array();
    for (const auto& p : probes)
        jp.push_back(
            {{"pixel", {p.x, p.y}},
             {"expected", {p.expected[0], p.expected[1], p.expected[2]}},
             {"got", {json_number(p.got[0]), json_number(p.got[1]), json_number(p.got[2])}},
             {"worst_rel", json_number(p.worst_rel)},
             {"rel_tol", p.rel_tol},
             {"abs_tol", p.abs_tol},
             {"pass", p.pass},
             {"why", p.why}});
    j["probes"] = jp;
    j["probes_failed"] = failed;
    return j;
}

/// compare's --metric with exactly one of --max / --min, naming a metric that exists.
Status check_metric_args(const CommandArgs& a) {
    if (!a.metric.empty()) {
        const auto names = metric_names();
        if (std::find(names.begin(), names.end(), a.metric) == names.end())
            return make_error(
                SourceLoc{"<command line>", 0, 0},
                fmt::format("unknown metric '{}' (metrics: {})", a.metric, fmt::join(names, ", ")));
        if (a.max_value.has_value() == a.min_value.has_value())
            return make_error(SourceLoc{"<command line>", 0, 0},
                              "--metric needs exactly one of --max or --min");
    } else if (a.max_value || a.min_value) {
        return make_error(SourceLoc{"<command line>", 0, 0}, "--max/--min need --metric");
    }
    return Ok{};
}

} // namespace

int cmd_render(const Registry& registry, const CommandArgs& a) {
    Expected<Scene> scene = load_scene(a.scene);
    if (!scene) return fail_with(scene.error());
    Expected<Plan> plan = plan_for(registry, *scene);
    if (!plan) return fail_with(plan.error());
    Expected<const Method*> m = usable_method(registry, *scene, a.method);
    if (!m) return fail_with(m.error());
    if (Status s = check_unique_knobs(a.sets, "--set"); !s) return fail_with(s.error());
    Expected<Options> opts = method_options(*scene, **m, a.sets);
    if (!opts) return fail_with(opts.error());
    // --aov-dir is a folder crosslight makes and replaces whole (the AOV names depend on the
    // method, so writing them into a user's folder could overwrite any file of theirs).
    const std::vector<fs::path> replaced =
        a.aov_dir.empty() ? std::vector<fs::path>{} : std::vector<fs::path>{a.aov_dir};
    if (Status s = check_output_file(a.output, {a.scene}, "-o", replaced); !s)
        return fail_with(s.error());
    if (!a.aov_dir.empty())
        if (Status s = check_output_folder(a.aov_dir, {a.scene, a.output}, "--aov-dir"); !s)
            return fail_with(s.error());
    Expected<RenderResult> r = (*m)->render(*scene, *opts);
    if (!r) return fail_with(r.error());
    std::vector<std::string> aov_files;
    std::unique_ptr<StagedFolder> aov_staging;
    if (!a.aov_dir.empty()) {
        auto staging = StagedFolder::create(a.aov_dir);
        if (!staging) return fail_with(staging.error());
        aov_staging = std::move(*staging);
        auto files = stage_aovs(*aov_staging, a.aov_dir, r->aovs);
        if (!files) return fail_with(files.error());
        aov_files = std::move(*files);
    }
    if (Status s = write_image(a.output, r->image); !s) return fail_with(s.error());
    if (aov_staging)
        if (Status s = aov_staging->commit(); !s) return fail_with(s.error());
    const auto probes = check_probes(*scene, a.method, r->image);
    int failed = 0;
    for (const auto& p : probes)
        failed += !p.pass;
    print_render_summary(*scene, a, *r, probes);
    if (a.json) print_json(render_json(*scene, a, *r, probes, aov_files, failed));
    return failed > 0 ? 1 : 0;
}

int cmd_reference(const Registry& registry, const CommandArgs& a) {
    Expected<Scene> scene = load_scene(a.scene);
    if (!scene) return fail_with(scene.error());
    const Oracle* o = registry.oracle(a.oracle);
    if (!o)
        return fail_with(make_error(SourceLoc{"<command line>", 0, 0},
                                    fmt::format("unknown oracle '{}' (oracles: {})", a.oracle,
                                                fmt::join(registry.oracle_names(), ", "))));
    const auto reasons = oracle_unsupported(*o, *scene);
    if (!reasons.empty())
        return fail_with(make_error(SourceLoc{scene->file.string(), 0, 0},
                                    fmt::format("oracle '{}' cannot render scene '{}': {}",
                                                a.oracle, scene->name, fmt::join(reasons, "; "))));
    if (Status s = check_output_file(a.output, {a.scene}, "-o"); !s) return fail_with(s.error());
    Expected<Reference> r = [&]() -> Expected<Reference> {
        const TempPath work(fs::temp_directory_path() /
                            fmt::format("crosslight-ref-{}", ::getpid()));
        if (Status s = make_folders(work.path()); !s) return s.error();
        return o->render(*scene, a.quality == "full" ? Quality::full : Quality::ci, work.path());
    }();
    if (!r) return fail_with(r.error());
    if (Status s = write_image(a.output, r->image); !s) return fail_with(s.error());
    const Provenance& p = r->provenance;
    print_error(fmt::format("{}: {} ({} {}) in {:.3f} s -> {}\n", scene->name, a.oracle, p.tool,
                            p.version, p.wall_seconds, a.output));
    if (a.json) {
        json j = provenance_json(p);
        j["scene"] = scene->name;
        j["oracle"] = a.oracle;
        j["output"] = a.output;
        j["cache_hit"] = p.cache_hit;
        j["quality"] = a.quality;
        print_json(j);
    }
    return 0;
}

int cmd_compare(const CommandArgs& a) {
    if (!a.maps_dir.empty()) {
        std::vector<fs::path> inputs{a.image_a, a.image_b};
        if (!a.mask.empty()) inputs.push_back(a.mask);
        if (Status s = check_output_folder(a.maps_dir, inputs, "--maps"); !s)
            return fail_with(s.error());
    }
    Expected<Image> ia = read_image(a.image_a);
    if (!ia) return fail_with(ia.error());
    Expected<Image> ib = read_image(a.image_b);
    if (!ib) return fail_with(ib.error());
    CompareOptions opts;
    if (!a.mask.empty()) {
        Expected<Image> m = read_image(a.mask, ReadOptions{Encoding::linear});
        if (!m) return fail_with(m.error());
        opts.mask = std::move(*m);
    }
    if (Status s = check_metric_args(a); !s) return fail_with(s.error());
    Expected<Comparison> c = compare_images(*ia, *ib, opts);
    if (!c) return fail_with(c.error());
    if (!a.maps_dir.empty()) {
        // A folder crosslight makes and replaces whole, like a report: never a half set of maps.
        auto staging = StagedFolder::create(a.maps_dir);
        if (!staging) return fail_with(staging.error());
        Status s = stage_maps(**staging, *c);
        if (s) s = (*staging)->commit();
        if (!s) return fail_with(s.error());
    }
    int rc = 0;
    std::string verdict;
    if (!a.metric.empty()) {
        const double v = c->metrics.count(a.metric) ? c->metrics.at(a.metric) : NAN;
        const bool ok = a.max_value ? v <= *a.max_value : v >= *a.min_value;
        const bool nonfinite =
            c->metrics.count("nonfinite_pixels") && c->metrics.at("nonfinite_pixels") > 0;
        rc = ok && !nonfinite ? 0 : 1;
        verdict = rc == 0 ? "pass" : "fail";
        print_error(
            fmt::format("{}: {} = {:.6g} {} {:.6g}{}\n", verdict, a.metric, v,
                        a.max_value ? "<=" : ">=", a.max_value ? *a.max_value : *a.min_value,
                        nonfinite ? " (NaN/Inf pixels)" : ""));
    }
    for (const auto& [k, v] : c->metrics)
        std::fprintf(stderr, "  %-16s %.6g\n", k.c_str(), v);
    std::fprintf(stderr, "  %-16s %.6g (least-squares scale of A onto B)\n", "gain", c->gain);
    for (const auto& [k, v] : c->after_gain)
        std::fprintf(stderr, "  %-16s %.6g (after gain)\n", k.c_str(), v);
    if (a.json) {
        json j;
        j["a"] = a.image_a;
        j["b"] = a.image_b;
        json m = json::object();
        for (const auto& [k, v] : c->metrics)
            m[k] = json_number(v);
        j["metrics"] = m;
        json g = json::object();
        for (const auto& [k, v] : c->after_gain)
            g[k] = json_number(v);
        j["after_gain"] = g;
        j["gain"] = json_number(c->gain);
        j["nan_test"] = c->nan_test;
        j["nan_reference"] = c->nan_reference;
        j["inf_test"] = c->inf_test;
        j["inf_reference"] = c->inf_reference;
        j["compared_pixels"] = c->compared_pixels;
        if (!verdict.empty()) j["verdict"] = verdict;
        print_json(j);
    }
    return rc;
}

int cmd_plan(const Registry& registry, const CommandArgs& a) {
    Expected<Scene> scene = load_scene(a.scene);
    if (!scene) return fail_with(scene.error());
    Expected<Plan> plan = plan_for(registry, *scene);
    if (!plan) return fail_with(plan.error());
    if (!a.json) {
        std::fputs(terminal_safe(format_plan(*plan)).c_str(), stdout);
        return 0;
    }
    const SceneFeatures& f = plan->features;
    json j;
    j["scene"] = plan->scene;
    j["features"] = {{"lights", f.lights},
                     {"shadow_casting_lights", f.shadow_casting_lights},
                     {"area_lights", f.area_lights},
                     {"textured_materials", f.textured_materials},
                     {"mirror_or_glass_materials", f.mirror_or_glass_materials},
                     {"emissive_materials", f.emissive_materials},
                     {"non_lambert_materials", f.non_lambert_materials},
                     {"meshes", f.meshes},
                     {"csg_objects", f.csg_objects},
                     {"probes", f.probes},
                     {"background_lights", f.background_lights}};
    j["methods"] = json::array();
    for (const auto& m : plan->methods) {
        json jm{{"name", m.name}, {"runs", m.runs}, {"reasons", m.reasons}};
        jm["passes"] = json::array();
        for (const auto& p : m.passes)
            jm["passes"].push_back({{"name", p.name}, {"needed", p.needed}, {"reason", p.reason}});
        j["methods"].push_back(jm);
    }
    j["oracles"] = json::array();
    for (const auto& o : plan->oracles)
        j["oracles"].push_back({{"name", o.name}, {"runs", o.runs}, {"reasons", o.reasons}});
    j["comparisons"] = json::array();
    for (const auto& c : plan->comparisons)
        j["comparisons"].push_back(
            {{"method", c.method}, {"against", c.against}, {"kind", c.kind}});
    j["probes"] = plan->probes;
    j["truth"] = plan->truth;
    print_json(j);
    return 0;
}

int cmd_export(const CommandArgs& a) {
    Expected<Scene> scene = load_scene(a.scene);
    if (!scene) return fail_with(scene.error());
    if (Status s = check_output_file(a.output, {a.scene}, "-o"); !s) return fail_with(s.error());
    if (a.export_to == "blender" && fs::path(a.output).extension() == ".blend") {
        // A .blend a user can open: the fixed loader builds the scene and saves it, no render.
        if (Status s =
                save_blend_file(*scene, BlenderEngine::cycles,
                                a.quality == "full" ? Quality::full : Quality::ci, a.output, 0.0);
            !s)
            return fail_with(s.error());
        print_error(fmt::format("wrote {}\n", a.output));
        return 0;
    }
    std::string text;
    if (a.export_to == "json") {
        text = scene_to_json(*scene).dump(2, ' ', false, json::error_handler_t::replace) + "\n";
    } else if (a.export_to == "povray") {
        if (auto why = povray_unsupported(*scene); !why.empty())
            print_error(fmt::format("warning: POV-Ray cannot render this scene exactly: {}\n",
                                    fmt::join(why, "; ")));
        auto so = povray_sdl_options(*scene, a.quality == "full" ? Quality::full : Quality::ci);
        if (!so) return fail_with(so.error());
        text = write_sdl(*scene, *so).text;
    } else {
        // The description the fixed loader (oracles/blender/loader.py) reads; render it with
        // blender -b --factory-startup --python loader.py -- FILE after setting output_dir.
        nlohmann::json d = blender_description(*scene, BlenderEngine::cycles,
                                               a.quality == "full" ? Quality::full : Quality::ci);
        d["output_dir"] = fs::absolute(fs::path(a.output)).parent_path().string();
        text = d.dump(1, ' ', false, json::error_handler_t::replace) + "\n";
    }
    // The premultiplied textures the SDL or the description names, beside it (written before
    // it, so a failure leaves no file that names a missing one).
    if (a.export_to != "json") {
        const std::vector<OracleTexture> textures = premultiplied_textures(*scene);
        const fs::path folder = fs::absolute(fs::path(a.output)).parent_path();
        for (const OracleTexture& t : textures)
            if (Status s = check_output_file((folder / t.file).string(), {a.scene}, "-o"); !s)
                return fail_with(s.error());
        if (Status s = write_oracle_textures(textures, folder); !s) return fail_with(s.error());
        for (const OracleTexture& t : textures)
            print_error(fmt::format("wrote {}\n", (folder / t.file).string()));
    }
    if (Status s = write_text_atomic(a.output, text); !s) return fail_with(s.error());
    return 0;
}

int cmd_validate(const Registry& registry, const CommandArgs& a) {
    SuiteOptions o;
    for (const auto& i : a.inputs)
        o.inputs.emplace_back(i);
    if (!a.out_dir.empty()) o.out = a.out_dir;
    if (!a.junit.empty()) o.junit = a.junit;
    if (!a.history.empty()) o.history = a.history;
    o.quality = a.quality == "full" ? Quality::full : Quality::ci;
    o.jobs = a.jobs;
    o.progress = !a.no_progress;
    o.command_line = a.command_line;
    if (!a.shard.empty()) {
        Expected<ShardSpec> shard = parse_shard(a.shard);
        if (!shard) return fail_with(shard.error());
        o.shard = *shard;
        o.balance_by_history = !a.history.empty();
    }
    return run_validate(registry, o);
}

int cmd_merge(const CommandArgs& a) {
    MergeOptions o;
    for (const auto& i : a.inputs)
        o.shards.emplace_back(i);
    if (!a.out_dir.empty()) o.out = a.out_dir;
    if (!a.junit.empty()) o.junit = a.junit;
    if (!a.history.empty()) o.history = a.history;
    o.command_line = a.command_line;
    return run_merge(o);
}

namespace {

json history_json(const fs::path& db, const HistoryTrends& t) {
    json runs = json::array();
    for (size_t k = 0; k < t.runs.size(); ++k)
        runs.push_back({{"id", t.runs[k]}, {"started", t.started[k]}});
    json comps = json::array();
    for (const HistorySeries& s : t.series) {
        json values = json::array(), limits = json::array();
        for (double v : s.values)
            values.push_back(json_number(v));
        for (double v : s.limits)
            limits.push_back(json_number(v));
        comps.push_back({{"scene", s.scene},
                         {"method", s.method},
                         {"against", s.against},
                         {"kind", s.kind},
                         {"metric", s.metric},
                         {"runs", s.runs},
                         {"values", values},
                         {"verdicts", s.verdicts},
                         {"limits", limits}});
    }
    return {{"history", db.string()}, {"runs", runs}, {"comparisons", comps}};
}

void print_history_text(const fs::path& db, const HistoryTrends& t) {
    print_error(fmt::format(
        "{}: {} run(s) shown{}\n", db.string(), t.runs.size(),
        t.runs.empty() ? "" : fmt::format(", {} .. {}", t.started.front(), t.started.back())));
    for (const HistorySeries& s : t.series) {
        std::string cells;
        for (size_t k = 0; k < s.values.size(); ++k)
            cells += fmt::format(" {}:{:.4g}{}", s.runs[k], s.values[k],
                                 s.verdicts[k] == "pass" ? "" : "(" + s.verdicts[k] + ")");
        std::printf("%s\n", terminal_safe(fmt::format("{} {} vs {} {}:{}", s.scene, s.method,
                                                      s.against, s.metric, cells))
                                .c_str());
    }
}

} // namespace

int cmd_history(const CommandArgs& a) {
    const fs::path db = a.history.empty() ? fs::path("history.sqlite") : fs::path(a.history);
    if (!a.record_bench.empty()) {
        Expected<RunRecord> run = bench_run(a.record_bench);
        if (!run) return fail_with(run.error());
        if (Status s = check_history(db); !s) return fail_with(s.error());
        Expected<int64_t> id = append_history(db, *run);
        if (!id) return fail_with(id.error());
        print_error(fmt::format("{}: recorded {} benchmark figure(s) as run {}\n", db.string(),
                                run->scenes[0].comparisons.size(), *id));
        return 0;
    }
    Expected<HistoryTrends> t = read_history(db, a.last);
    if (!t) return fail_with(t.error());
    if (a.json)
        print_json(history_json(db, *t));
    else
        print_history_text(db, *t);
    return 0;
}

int cmd_study(const Registry& registry, const CommandArgs& a) {
    std::vector<std::string> fixed_and_swept = a.sets;
    fixed_and_swept.insert(fixed_and_swept.end(), a.sweeps.begin(), a.sweeps.end());
    using Flag = std::pair<const std::vector<std::string>*, const char*>;
    for (const auto& [list, flag] :
         {Flag{&a.sets, "--set"}, Flag{&a.sweeps, "--sweep"}, Flag{&a.truth_sets, "--truth-set"},
          Flag{&fixed_and_swept, "--set and --sweep"}})
        if (Status s = check_unique_knobs(*list, flag); !s) return fail_with(s.error());
    if (a.method.empty() == a.oracle.empty())
        return fail_with(make_error(SourceLoc{"<command line>", 0, 0},
                                    "study needs --method M or --oracle O (one of them)"));
    StudyOptions o;
    o.scene = a.scene;
    o.method = a.method.empty() ? a.oracle : a.method;
    o.is_oracle = !a.oracle.empty();
    o.quality = a.quality == "full" ? Quality::full : Quality::ci;
    o.sweeps = a.sweeps;
    o.sets = a.sets;
    o.truth_sets = a.truth_sets;
    o.repeat = a.repeat;
    o.seeds = a.seeds;
    o.out = a.out_dir.empty() ? "study" : a.out_dir;
    o.json = a.json;
    o.command_line = a.command_line;
    return run_study(registry, o);
}

int cmd_accept(const CommandArgs& a) {
    const fs::path report = a.out_dir.empty() ? fs::path("report") : fs::path(a.out_dir);
    std::ifstream f(report / "results.json");
    if (!f)
        return fail_with(io_error((report / "results.json").string(),
                                  "no report to accept from: run `crosslight validate` first"));
    json j;
    try {
        f >> j;
    } catch (const json::exception& e) {
        return fail_with(
            io_error((report / "results.json").string(), std::string("unreadable: ") + e.what()));
    }
    auto run = run_from_json(j);
    if (!run)
        return fail_with(
            io_error((report / "results.json").string(), "not a crosslight results file"));
    // Scenes named on the command line are matched by file path or by scene name.
    auto wanted = [&](const SceneRecord& s) {
        if (a.inputs.empty()) return true;
        for (const auto& i : a.inputs) {
            std::error_code ec;
            if (i == s.name || fs::equivalent(i, s.file, ec)) return true;
        }
        return false;
    };
    int accepted = 0, matched = 0;
    for (const auto& s : run->scenes) {
        if (!wanted(s)) continue;
        ++matched;
        for (const auto& c : s.comparisons) {
            if (c.kind != "regression") continue;
            const bool needs = c.verdict == Verdict::fail || c.verdict == Verdict::na;
            if (!needs && !a.all) continue;
            const auto r =
                std::find_if(s.renders.begin(), s.renders.end(),
                             [&](const RenderRecord& x) { return x.method == c.method; });
            if (r == s.renders.end() || !r->ok || r->image_exr.empty()) {
                print_error(
                    fmt::format("{} {}: no output to accept (render failed)\n", s.name, c.method));
                continue;
            }
            const fs::path golden = golden_path(s.file, s.name, c.method);
            if (Status st = make_folders(golden.parent_path()); !st) return fail_with(st.error());
            TempPath tmp(golden.string() + fmt::format(".tmp{}", ::getpid()));
            std::error_code ec;
            fs::copy_file(report / r->image_exr, tmp.path(), fs::copy_options::overwrite_existing,
                          ec);
            if (!ec) fs::rename(tmp.path(), golden, ec);
            if (ec)
                return fail_with(io_error(golden.string(), "cannot write golden: " + ec.message()));
            tmp.release();
            print_error(fmt::format("accepted {} -> {}\n", (report / r->image_exr).string(),
                                    golden.string()));
            ++accepted;
        }
    }
    if (!a.inputs.empty() && matched == 0)
        return fail_with(make_error(SourceLoc{"<command line>", 0, 0},
                                    "none of the named scenes is in the last report"));
    std::fprintf(stderr, "%d golden(s) written\n", accepted);
    return 0;
}

namespace {

const char* type_name(KnobType t) {
    switch (t) {
    case KnobType::integer:
        return "integer";
    case KnobType::real:
        return "real";
    case KnobType::choice:
        return "choice";
    case KnobType::boolean:
        return "bool";
    case KnobType::text:
        break;
    }
    return "text";
}

json knob_json(const Knob& k) {
    json j = {{"name", k.name},
              {"type", type_name(k.type)},
              {"default", k.default_value},
              {"help", k.help},
              {"cost_axis", k.cost_axis}};
    if (k.numeric()) j["range"] = {k.min, k.max};
    if (k.type == KnobType::choice) j["choices"] = k.choices;
    if (!k.word.empty()) j["word"] = k.word;
    if (!k.unit.empty()) j["unit"] = k.unit;
    if (k.kind == KnobKind::pixel_samples) j["per_pixel"] = true;
    return j;
}

} // namespace

int cmd_methods(const Registry& registry, const CommandArgs& a) {
    std::vector<const Method*> list = registry.method_list();
    if (!a.method.empty()) {
        const Method* m = registry.method(a.method);
        if (!m)
            return fail_with(make_error(SourceLoc{"<command line>", 0, 0},
                                        fmt::format("unknown method '{}' (methods: {})", a.method,
                                                    fmt::join(registry.method_names(), ", "))));
        list = {m};
    }
    json j = json::array();
    for (const Method* m : list) {
        json jm = {
            {"name", m->name()}, {"description", m->description()}, {"knobs", json::array()}};
        for (const Knob& k : m->knobs())
            jm["knobs"].push_back(knob_json(k));
        j.push_back(jm);
        if (a.json) continue;
        std::printf("%s: %s\n", m->name().c_str(), m->description().c_str());
        for (const Knob& k : m->knobs())
            std::printf("  %s\n", describe_knob(k).c_str());
    }
    if (a.json) std::printf("%s\n", json{{"methods", j}}.dump(2).c_str());
    return 0;
}

} // namespace cl
