#include "reports/suite/suite.h"

#include "core/base/parallel.h"
#include "core/base/timing.h"
#include "core/image/image_io.h"
#include "core/scene/knob.h"
#include "core/scene/loader.h"
#include "core/scene/planner.h"
#include "reports/suite/breakpoint.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/history.h"
#include "reports/suite/html.h"
#include "reports/suite/junit.h"
#include "reports/suite/metamorphic.h"
#include "reports/suite/outputs.h"
#include "reports/suite/statistics.h"
#include "reports/suite/study.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;

namespace {

std::string host_name() {
    char buf[256] = {0};
    return ::gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string("unknown");
}

/// One scene with everything the cells produce for it.
struct SceneWork {
    Scene scene;
    Plan plan;
    SceneRecord record;
    std::vector<RenderResult> results;          ///< parallel to record.renders
    std::vector<std::optional<Reference>> refs; ///< parallel to record.references
};

struct Cell {
    size_t scene;
    bool is_render;
    size_t index; ///< into renders or references of that scene
};

/// A terminal progress bar on stderr; silent when stderr is not a terminal (CI logs get one
/// line per finished cell instead, which is what a log reader wants).
class Progress {
  public:
    Progress(size_t total, bool enabled) : m_total(total), m_enabled(enabled), m_tty(::isatty(2)) {}
    void done(const std::string& what, double seconds, bool ok) {
        std::lock_guard lock(m_mutex);
        ++m_done;
        if (!m_enabled) return;
        if (m_tty) {
            const int width = 30;
            const int filled = int(width * m_done / std::max<size_t>(m_total, 1));
            std::fprintf(stderr, "\r[%s%s] %zu/%zu %-40.40s",
                         std::string(size_t(filled), '#').c_str(),
                         std::string(size_t(width - filled), '.').c_str(), m_done, m_total,
                         terminal_safe(what).c_str());
            if (m_done == m_total) std::fprintf(stderr, "\n");
        } else {
            std::fprintf(stderr, "[%zu/%zu] %s %s (%.2f s)\n", m_done, m_total,
                         terminal_safe(what).c_str(), ok ? "done" : "FAILED", seconds);
        }
        std::fflush(stderr);
    }

  private:
    size_t m_total, m_done = 0;
    bool m_enabled, m_tty;
    std::mutex m_mutex;
};

std::string shell_quote(const std::string& s) {
    if (s.find_first_of(" \t'\"\\$`!*?;&|<>()") == std::string::npos) return s;
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

/// Display exposure shared by the images of one comparison, so they can be flipped:
/// 1 unless the reference is brighter than 1 at its 99th percentile (then it maps there).
double display_exposure(const Image& ref) {
    std::vector<float> v;
    v.reserve(size_t(ref.pixel_count()));
    for (int y = 0; y < ref.height(); ++y)
        for (int x = 0; x < ref.width(); ++x) {
            const Vec3f c = ref.rgb(x, y);
            const float m = std::max({c.x, c.y, c.z});
            if (std::isfinite(m)) v.push_back(m);
        }
    if (v.empty()) return 1.0;
    const size_t k = std::min(v.size() - 1, size_t(double(v.size()) * 0.99));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k] > 1.0f ? 1.0 / v[k] : 1.0;
}

Image exposed(const Image& img, double exposure) {
    Image out(img.width(), img.height(), 3);
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            out.set_rgb(x, y, img.rgb(x, y) * float(exposure));
    return out;
}

/// Writes the report's images into the staging folder from any thread. A failed write is kept
/// and fails the run (nothing is published), never a note: a report with holes is no report.
class ImageWriter {
  public:
    explicit ImageWriter(fs::path root) : m_root(std::move(root)) {}
    /// Writes `img` as ROOT/rel; returns rel, or "" after keeping the error.
    std::string write(const std::string& rel, const Image& img) {
        Status s = make_folders((m_root / rel).parent_path());
        if (s) s = write_image((m_root / rel).string(), img);
        if (s) return rel;
        std::lock_guard lock(m_mutex);
        m_errors.push_back(s.error());
        m_failed = true;
        return "";
    }
    bool failed() const { return m_failed; }
    std::vector<Diagnostic> errors() const {
        std::lock_guard lock(m_mutex);
        return m_errors;
    }
    const fs::path& root() const { return m_root; }

  private:
    fs::path m_root;
    mutable std::mutex m_mutex;
    std::vector<Diagnostic> m_errors;
    std::atomic<bool> m_failed{false};
};

/// Judges c again on the noise-test metrics now in c.metrics, where the scene's tolerance for
/// the pair is on one of them; a tolerance on any other metric was judged already.
void rejudge_on_noise(ComparisonRecord& c, const Scene& scene) {
    const auto tol = tolerance_for(scene, c.method, c.against);
    if (!tol || (tol->metric != "bias_z" && tol->metric != "fdr_fraction")) return;
    Comparison cc;
    cc.metrics = c.metrics;
    cc.after_gain = c.after_gain;
    cc.gain = c.gain;
    apply_tolerance(c, cc, tol);
}

/// Method against method where one side is Monte Carlo with a `variance` AOV (pathtrace): is
/// the difference explained by that side's noise? The noisy side plays the test (its variance
/// AOV), the other the reference with zero noise (given twice), and the signed bias is turned
/// back to test minus reference. Two noisy sides add their variances.
void cross_noise_test(ComparisonRecord& c, const Scene& scene, const RenderResult& test,
                      const RenderResult& other, std::vector<std::string>& notes) {
    const auto tv = test.aovs.find("variance");
    const auto ov = other.aovs.find("variance");
    const bool test_noisy = tv != test.aovs.end(), other_noisy = ov != other.aovs.end();
    if (!test_noisy && !other_noisy) return;
    Image variance;
    if (test_noisy && other_noisy) {
        variance = tv->second;
        if (!variance.same_shape(ov->second)) return;
        for (size_t k = 0; k < variance.data().size(); ++k)
            variance.data()[k] += ov->second.data()[k];
    } else {
        variance = test_noisy ? tv->second : ov->second;
    }
    const Image& noisy = other_noisy && !test_noisy ? other.image : test.image;
    const Image& exact = other_noisy && !test_noisy ? test.image : other.image;
    const double sign = other_noisy && !test_noisy ? -1.0 : 1.0;
    Expected<NoiseTest> nt = two_sample_test(noisy, variance, exact, exact);
    if (!nt) {
        notes.push_back(nt.error().format());
        return;
    }
    c.metrics["bias_z"] = nt->bias_z;
    c.metrics["fdr_fraction"] = nt->fdr_fraction;
    c.metrics["mean_difference"] = sign * nt->mean_difference;
    rejudge_on_noise(c, scene);
}

/// Where both sides report which pixels their triangles cover (raster and its OpenGL twin),
/// coverage must be identical: both follow the same rules (8 sub-pixel bits, top-left fill,
/// pixel-centre samples), so one differing pixel is a real rasterization difference, not
/// precision. Counted and shown as coverage_mismatch; any mismatch fails the comparison.
void check_coverage(ComparisonRecord& c, const RenderResult& test, const Reference& ref) {
    const auto a = test.aovs.find("coverage");
    const auto b = ref.aovs.find("coverage");
    if (a == test.aovs.end() || b == ref.aovs.end()) return;
    if (!a->second.same_shape(b->second)) {
        c.verdict = Verdict::error;
        c.reason = "coverage images differ in shape";
        return;
    }
    int64_t differ = 0;
    const auto& x = a->second.data();
    const auto& y = b->second.data();
    for (size_t k = 0; k < x.size(); ++k)
        differ += x[k] != y[k];
    c.metrics["coverage_mismatch"] = double(differ);
    if (differ > 0 && (c.verdict == Verdict::pass || c.verdict == Verdict::warn)) {
        c.verdict = Verdict::fail;
        c.reason = fmt::format(
            "coverage differs in {} pixel(s): the same rasterization rules must cover the "
            "same pixels; {}",
            differ, c.reason);
    }
}

void compare_judged(ComparisonRecord& c, const std::optional<ToleranceSpec>& tol, const Image& test,
                    const Image& ref, const Image& mask, ImageWriter& images,
                    const std::string& prefix, std::vector<std::string>& notes,
                    const Image* test_variance = nullptr, const Image* ref_second = nullptr) {
    CompareOptions opts;
    opts.mask = mask;
    if (tol) opts.threshold = tol->threshold;
    Expected<Comparison> cmp = compare_images(test, ref, opts);
    if (!cmp) {
        c.verdict = Verdict::error;
        c.reason = cmp.error().message;
        return;
    }
    // A Monte Carlo reference with a second seed: bias against its measured noise. A noisy test
    // against an exact reference (a closed form) asked for bias_z: the reference given twice
    // (zero noise), so the image mean is judged against the test's own variance AOV.
    if (!ref_second && test_variance && tol && tol->metric == "bias_z") ref_second = &ref;
    if (ref_second) {
        NoiseTestOptions no;
        no.mask = mask;
        if (auto nt = two_sample_test(test, test_variance ? *test_variance : Image(), ref,
                                      *ref_second, no)) {
            cmp->metrics["bias_z"] = nt->bias_z;
            cmp->metrics["fdr_fraction"] = nt->fdr_fraction;
            cmp->metrics["noise_rmse"] = nt->noise_rmse;
            cmp->metrics["mean_difference"] = nt->mean_difference;
        } else {
            notes.push_back(nt.error().format());
        }
    }
    apply_tolerance(c, *cmp, tol);
    const double exposure = display_exposure(ref);
    c.image_test = images.write(prefix + ".test.png", exposed(test, exposure));
    c.image_ref = images.write(prefix + ".ref.png", exposed(ref, exposure));
    const auto abs_map = cmp->maps.find("abs");
    if (abs_map != cmp->maps.end()) {
        // Heat scale: the tolerance's absolute equivalent where known, else the largest error,
        // so "red" means "at the limit" when a limit exists.
        double vmax = c.metrics.count("max_abs") ? c.metrics.at("max_abs") : 1.0;
        if (c.metric == "max_abs" && c.limit > 0) vmax = c.limit;
        c.image_diff = images.write(prefix + ".diff.png", heatmap(abs_map->second, vmax));
    }
    const auto flip_map = cmp->maps.find("flip_hdr");
    if (flip_map != cmp->maps.end())
        c.image_flip = images.write(prefix + ".flip.png", heatmap(flip_map->second, 1.0));
}

/// compare_judged with the scene's tolerance for the pair (c.method, c.against).
void compare_pair(ComparisonRecord& c, const Scene& scene, const Image& test, const Image& ref,
                  const Image& mask, ImageWriter& images, const std::string& prefix,
                  std::vector<std::string>& notes, const Image* test_variance = nullptr,
                  const Image* ref_second = nullptr) {
    compare_judged(c, tolerance_for(scene, c.method, c.against), test, ref, mask, images, prefix,
                   notes, test_variance, ref_second);
}

/// One [[check.study]] of a scene, after its cells: the plan's truth reference is reused when
/// the cells rendered it.
/// The studies of one figure share its first study's truth through `figure_truth`.
StudyRecord run_scene_study(const Registry& registry, const SceneWork& w, const StudySpec& spec,
                            Quality quality, std::shared_ptr<const StudyTruth>* figure_truth) {
    StudyRecord rec;
    rec.method = spec.method;
    rec.is_oracle = spec.is_oracle;
    rec.figure = spec.figure;
    rec.why = spec.why;
    StudyRequest req;
    req.method = spec.method;
    req.is_oracle = spec.is_oracle;
    req.quality = quality;
    for (const auto& v : spec.sweeps)
        req.sweeps.push_back(v.text);
    for (const auto& v : spec.sets)
        req.sets.push_back(v.text);
    for (const auto& v : spec.truth_sets)
        req.truth_sets.push_back(v.text);
    req.repeat = spec.repeat;
    req.seeds = spec.seeds;
    rec.sweep = req.sweeps;
    rec.set = req.sets;
    rec.truth_set = req.truth_sets;
    const Reference* plan_truth = nullptr;
    for (size_t i = 0; i < w.record.references.size(); ++i)
        if (w.record.references[i].oracle == w.plan.truth && w.record.references[i].ok && w.refs[i])
            plan_truth = &*w.refs[i];
    print_error(fmt::format("study {}: {}\n", w.scene.name, spec.method));
    Expected<StudyOutcome> out = measure_study(registry, w.scene, req, plan_truth, figure_truth);
    if (!out)
        rec.error = out.error().format();
    else
        rec.outcome = std::move(*out);
    return rec;
}

/// A study's expected order as a verdict (kind "study"): the fitted order along the axis must
/// lie in [lo, hi] for every group of the other axes; a curve that cannot be fitted fails too,
/// since a flattened curve is what a convergence regression looks like.
ComparisonRecord study_verdict(const StudySpec& spec, const StudyRecord& rec) {
    ComparisonRecord c;
    c.kind = "study";
    c.method = spec.method;
    const std::string axis = !spec.expect_axis.empty()  ? spec.expect_axis
                             : rec.outcome.axes.empty() ? std::string()
                                                        : rec.outcome.axes.front();
    const std::string against = spec.expect_against == "time" ? "time" : axis;
    c.against = fmt::format("order({} vs {})", axis, against);
    c.metric = "order";
    const double lo = (*spec.expect_order)[0], hi = (*spec.expect_order)[1];
    c.limit = hi;
    c.why = spec.why;
    c.value = NAN;
    if (!rec.error.empty()) {
        c.verdict = Verdict::error;
        c.reason = "the study did not run: " + rec.error;
        return c;
    }
    c.verdict = Verdict::pass;
    int fits = 0;
    for (const StudyFit& f : rec.outcome.fits) {
        if (f.axis != axis || f.against != against) continue;
        ++fits;
        const std::string where =
            f.group.empty() ? "" : fmt::format(" [{}]", fmt::join(f.group, " "));
        if (!f.fit.fitted()) {
            c.verdict = Verdict::fail;
            c.reason += fmt::format("no order{}: {}; ", where, f.fit.reason);
            continue;
        }
        if (!std::isfinite(c.value) ||
            std::abs(f.fit.order - 0.5 * (lo + hi)) > std::abs(c.value - 0.5 * (lo + hi)))
            c.value = f.fit.order; // the group furthest from the expected range's centre
        const bool inside = f.fit.order >= lo && f.fit.order <= hi;
        if (!inside) c.verdict = Verdict::fail;
        c.reason +=
            fmt::format("order{} {:.3f} [95%: {:.3f}, {:.3f}] {} [{}, {}]; ", where, f.fit.order,
                        f.fit.lo, f.fit.hi, inside ? "within" : "OUTSIDE", lo, hi);
    }
    if (fits == 0) {
        c.verdict = Verdict::error;
        c.reason = fmt::format("the study has no fit of {} against {} (axes: {})", axis, against,
                               fmt::join(rec.outcome.axes, ", "));
    }
    if (c.reason.size() >= 2 && c.reason.ends_with("; ")) c.reason.resize(c.reason.size() - 2);
    return c;
}

/// The run as results.json holds it: the record plus the id of its row in the history.
/// `extra` holds what a shard or a merge adds (shard.h); a shard has no history run (null).
std::string results_json(const RunRecord& run, std::optional<int64_t> history_run_id,
                         const nlohmann::json& extra) {
    nlohmann::json j = to_json(run);
    j["history_run_id"] = history_run_id ? nlohmann::json(*history_run_id) : nlohmann::json();
    for (const auto& [k, v] : extra.items())
        j[k] = v;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// Everything the run will write, checked before anything is rendered: a bad --out, --history
/// or --junit costs nothing and writes nothing.
Status check_run_outputs(const SuiteOptions& o, const std::vector<fs::path>& inputs) {
    std::vector<fs::path> keep = inputs;
    keep.push_back(o.history);
    // The names a report of a crosslight older than the marker holds, and nothing else.
    const std::vector<std::string> legacy = {"results.json", "index.html", "junit.xml", "images"};
    if (Status s = check_output_folder(o.out, keep, "--out", legacy); !s) return s;
    if (!o.shard)
        if (Status s = check_history(o.history); !s) return s;
    if (o.junit)
        if (Status s = check_output_file(*o.junit, keep, "--junit", {o.out}); !s) return s;
    return Ok{};
}

/// Loads and plans every scene (phase 1): a bad scene stops the run before anything is
/// written. Prints each diagnostic; nullopt when any scene failed or two share a name.
std::optional<std::vector<SceneWork>> load_scenes(const Registry& registry,
                                                  const std::vector<fs::path>& files) {
    std::vector<SceneWork> work;
    int load_errors = 0;
    for (const fs::path& f : files) {
        Expected<Scene> scene = load_scene(f);
        if (!scene) {
            print_error(scene.error().format());
            ++load_errors;
            continue;
        }
        Expected<Plan> plan =
            make_plan(*scene, registry.method_list(), registry.candidates(*scene));
        if (!plan) {
            print_error(plan.error().format());
            ++load_errors;
            continue;
        }
        SceneWork w{std::move(*scene), std::move(*plan), {}, {}, {}};
        w.record.name = w.scene.name;
        w.record.file = f.string();
        w.record.topic = f.parent_path().filename().string();
        w.record.plan_text = format_plan(w.plan);
        for (const auto& m : w.plan.methods)
            if (!m.runs) w.record.skipped[m.name] = fmt::format("{}", fmt::join(m.reasons, "; "));
        for (const auto& o : w.plan.oracles)
            if (!o.runs) w.record.skipped[o.name] = fmt::format("{}", fmt::join(o.reasons, "; "));
        for (const auto& m : w.plan.methods)
            if (m.runs) {
                RenderRecord r;
                r.method = m.name;
                w.record.renders.push_back(r);
            }
        for (const auto& o : w.plan.oracles)
            if (o.runs) {
                ReferenceRecord r;
                r.oracle = o.name;
                w.record.references.push_back(r);
            }
        w.results.resize(w.record.renders.size());
        w.refs.resize(w.record.references.size());
        work.push_back(std::move(w));
    }
    if (load_errors > 0) {
        std::fprintf(stderr, "crosslight: %d scene(s) failed to load; nothing was run or written\n",
                     load_errors);
        return std::nullopt;
    }
    // Scene names are the keys of goldens, history rows and report anchors: they must be unique.
    for (size_t i = 0; i < work.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            if (work[i].scene.name == work[j].scene.name) {
                print_error(fmt::format("{}: error: scene name '{}' is also used by {}\n",
                                        work[i].record.file, work[i].scene.name,
                                        work[j].record.file));
                return std::nullopt;
            }
    return work;
}

/// One of our methods on one scene; its EXR goes into the report.
bool run_render_cell(const Registry& registry, SceneWork& w, size_t index, ImageWriter& images,
                     std::string& label) {
    RenderRecord& r = w.record.renders[index];
    label = w.scene.name + " " + r.method;
    const Method* m = registry.method(r.method);
    r.command = fmt::format("crosslight render {} --method {} -o {}.{}.exr",
                            shell_quote(w.record.file), r.method, w.scene.name, r.method);
    Expected<Options> opts = method_options(w.scene, *m, {});
    Expected<RenderResult> res =
        opts ? m->render(w.scene, *opts) : Expected<RenderResult>(opts.error());
    if (!res) {
        r.error = res.error().format();
        return false;
    }
    r.ok = true;
    r.wall_seconds = res->wall_seconds;
    r.cpu_seconds = res->cpu_seconds;
    r.counters = res->counters;
    r.settings = res->settings;
    r.warnings = res->warnings;
    r.nan_values = res->image.nan_count();
    r.inf_values = res->image.inf_count();
    r.image_exr = images.write(fmt::format("images/{}/{}.exr", w.scene.name, r.method), res->image);
    w.results[index] = std::move(*res);
    return true;
}

/// One oracle on one scene, in a work folder inside the staging folder; its EXR goes into the
/// report.
bool run_reference_cell(const Registry& registry, SceneWork& w, size_t index, const RunRecord& run,
                        Quality quality, ImageWriter& images, std::string& label) {
    ReferenceRecord& r = w.record.references[index];
    label = w.scene.name + " " + r.oracle;
    const Oracle* o = registry.oracle(r.oracle);
    if (o) r.covers = o->covers(), r.shares = o->shares();
    r.command =
        fmt::format("crosslight reference {} --oracle {} --quality {} -o {}.{}.exr",
                    shell_quote(w.record.file), r.oracle, run.quality, w.scene.name, r.oracle);
    const TempPath work_dir(images.root() / "work" / w.scene.name / r.oracle);
    if (Status s = make_folders(work_dir.path()); !s) {
        r.error = s.error().format();
        r.exit_code = exit_code(s.error().kind);
        return false;
    }
    Expected<Reference> ref = o->render(w.scene, quality, work_dir.path());
    if (!ref) {
        r.error = ref.error().format();
        r.exit_code = exit_code(ref.error().kind);
        return false;
    }
    r.ok = true;
    const Provenance& p = ref->provenance;
    r.wall_seconds = p.wall_seconds;
    r.tool = p.tool;
    r.version = p.version;
    r.settings = p.settings;
    r.samples = p.samples;
    r.seed = p.seed;
    r.input_hash = p.input_hash;
    r.cache_hit = p.cache_hit;
    r.log = p.log;
    r.image_exr = images.write(fmt::format("images/{}/{}.exr", w.scene.name, r.oracle), ref->image);
    w.refs[index] = std::move(*ref);
    return true;
}

/// Every render and every reference (phase 3), independent, `jobs` at once on the one pool
/// (core/base/parallel.h), which --threads bounds. After a failed
/// write no new cell starts: the run cannot be published anyway.
void run_cells(const Registry& registry, const SuiteOptions& options, const RunRecord& run,
               std::vector<SceneWork>& work, ImageWriter& images) {
    std::vector<Cell> cells;
    for (size_t s = 0; s < work.size(); ++s) {
        for (size_t i = 0; i < work[s].record.renders.size(); ++i)
            cells.push_back({s, true, i});
        for (size_t i = 0; i < work[s].record.references.size(); ++i)
            cells.push_back({s, false, i});
    }
    Progress progress(cells.size(), options.progress);
    parallel_jobs(int64_t(cells.size()), options.jobs, [&](int64_t k) {
        if (images.failed()) return;
        const Cell& cell = cells[size_t(k)];
        SceneWork& w = work[cell.scene];
        Stopwatch sw;
        std::string label;
        const bool ok = cell.is_render ? run_render_cell(registry, w, cell.index, images, label)
                                       : run_reference_cell(registry, w, cell.index, run,
                                                            options.quality, images, label);
        progress.done(label, sw.wall_seconds(), ok);
    });
}

/// One comparison the plan asks for: regression against the golden, method against method, or
/// method against oracle.
ComparisonRecord compare_planned(const SceneWork& w, const PlannedComparison& pc,
                                 ImageWriter& images, std::vector<std::string>& notes) {
    ComparisonRecord c;
    c.method = pc.method;
    c.against = pc.against;
    c.kind = pc.kind;
    const auto ri = std::find_if(w.record.renders.begin(), w.record.renders.end(),
                                 [&](const RenderRecord& r) { return r.method == pc.method; });
    const size_t rix = size_t(ri - w.record.renders.begin());
    c.wall_seconds = ri->wall_seconds;
    if (!ri->ok) {
        c.verdict = Verdict::error;
        c.reason = "render failed: " + ri->error;
        return c;
    }
    const Image& test = w.results[rix].image;
    const std::string prefix =
        fmt::format("images/{}/{}-vs-{}", w.scene.name, pc.method, pc.against);
    if (pc.kind == "regression") {
        const fs::path golden = golden_path(w.record.file, w.scene.name, pc.method);
        c.command = fmt::format("crosslight accept {}", shell_quote(w.record.file));
        if (!fs::exists(golden)) {
            c.verdict = Verdict::na;
            c.reason = fmt::format(
                "no golden yet ({}); `crosslight accept {}` makes the current output the golden",
                golden.string(), shell_quote(w.record.file));
        } else if (Expected<Image> g = read_image(golden.string()); !g) {
            c.verdict = Verdict::error;
            c.reason = g.error().format();
        } else {
            compare_pair(c, w.scene, test, *g, Image(), images, prefix, notes);
        }
    } else if (pc.kind == "cross") {
        // Method against method (the scene named the pair and its bound).
        const auto oi = std::find_if(w.record.renders.begin(), w.record.renders.end(),
                                     [&](const RenderRecord& r) { return r.method == pc.against; });
        const size_t oix = size_t(oi - w.record.renders.begin());
        c.command = fmt::format("crosslight compare {}.{}.exr {}.{}.exr", w.scene.name, pc.method,
                                w.scene.name, pc.against);
        if (oi == w.record.renders.end() || !oi->ok) {
            c.verdict = Verdict::error;
            c.reason = "render failed: " +
                       (oi == w.record.renders.end() ? std::string("not run") : oi->error);
        } else {
            const RenderResult& other = w.results[oix];
            compare_pair(c, w.scene, test, other.image, Image(), images, prefix, notes);
            cross_noise_test(c, w.scene, w.results[rix], other, notes);
        }
    } else {
        const auto fi =
            std::find_if(w.record.references.begin(), w.record.references.end(),
                         [&](const ReferenceRecord& r) { return r.oracle == pc.against; });
        const size_t fix = size_t(fi - w.record.references.begin());
        if (fi != w.record.references.end()) c.covers = fi->covers, c.shares = fi->shares;
        c.command = fmt::format("crosslight compare {}.{}.exr {}.{}.exr", w.scene.name, pc.method,
                                w.scene.name, pc.against);
        if (!fi->ok) {
            c.verdict = Verdict::error;
            c.reason = "oracle error: " + fi->error;
        } else {
            const Reference& ref = *w.refs[fix];
            const auto var = w.results[rix].aovs.find("variance");
            compare_pair(c, w.scene, test, ref.image, ref.mask, images, prefix, notes,
                         var != w.results[rix].aovs.end() ? &var->second : nullptr,
                         ref.second_seed ? &*ref.second_seed : nullptr);
            check_coverage(c, w.results[rix], ref);
        }
    }
    return c;
}

/// Calibration: every other oracle against the closed form, where the closed form runs.
void calibrate_oracles(SceneWork& w, ImageWriter& images, std::vector<std::string>& notes) {
    const auto analytic =
        std::find_if(w.record.references.begin(), w.record.references.end(),
                     [](const ReferenceRecord& r) { return r.oracle == "analytic"; });
    if (analytic == w.record.references.end()) return;
    const size_t aix = size_t(analytic - w.record.references.begin());
    for (size_t i = 0; i < w.record.references.size(); ++i) {
        if (i == aix) continue;
        const ReferenceRecord& r = w.record.references[i];
        ComparisonRecord c;
        c.method = r.oracle;
        c.against = "analytic";
        c.kind = "calibration";
        c.wall_seconds = r.wall_seconds;
        c.command = fmt::format("crosslight compare {}.{}.exr {}.analytic.exr", w.scene.name,
                                r.oracle, w.scene.name);
        if (!r.ok || !analytic->ok) {
            c.verdict = Verdict::error;
            c.reason = "oracle error: " + (r.ok ? analytic->error : r.error);
        } else {
            // The closed form is noiseless: the oracle's own two seeds measure its noise.
            const Reference& ref = *w.refs[aix];
            const Reference& orc = *w.refs[i];
            compare_pair(c, w.scene, orc.image, ref.image, ref.mask, images,
                         fmt::format("images/{}/{}-vs-analytic", w.scene.name, r.oracle), notes,
                         nullptr, nullptr);
            if (orc.second_seed) {
                NoiseTestOptions no;
                no.mask = ref.mask;
                // Test = analytic, reference = the oracle: its seed difference is the noise.
                if (auto nt =
                        two_sample_test(ref.image, Image(), orc.image, *orc.second_seed, no)) {
                    c.metrics["bias_z"] = nt->bias_z;
                    c.metrics["fdr_fraction"] = nt->fdr_fraction;
                    c.metrics["noise_rmse"] = nt->noise_rmse;
                    c.metrics["mean_difference"] = -nt->mean_difference;
                    rejudge_on_noise(c, w.scene);
                }
            }
        }
        w.record.comparisons.push_back(c);
    }
}

/// Comparisons, probes, regression against goldens, calibration and studies of one scene
/// (phase 4).
/// One metamorphic relation for one renderer: the weighted sum of its images of the derived
/// scenes against base_weight x its image of the scene (the cell's), with the relation's own
/// tolerance; its images are written under `prefix` (one per relation entry and renderer).
ComparisonRecord judge_relation(const std::string& prefix, const MetamorphicSpec& spec,
                                const MetamorphicCase& mc, const std::string& subject,
                                const Image& base,
                                const std::function<Expected<Image>(const Scene&)>& render,
                                ImageWriter& images, std::vector<std::string>& notes) {
    ComparisonRecord c;
    c.kind = "metamorphic";
    c.method = subject;
    c.against = spec.relation;
    const Tolerance& t = spec.tolerance;
    // The relation in words goes with its reason into the record (apply_tolerance sets why).
    const ToleranceSpec tol{t.metric, t.max, t.is_min, t.threshold, mc.expected + ": " + t.why,
                            true};
    c.why = tol.why; // kept when a derived scene does not render
    const Stopwatch sw;
    Image sum;
    for (size_t k = 0; k < mc.scenes.size(); ++k) {
        Expected<Image> im = render(mc.scenes[k]);
        if (!im) {
            c.verdict = Verdict::error;
            c.reason = fmt::format("the derived scene {} of {} did not render: {}", k + 1,
                                   mc.scenes.size(), im.error().format());
            return c;
        }
        if (mc.flip) *im = flipped_left_right(*im);
        if (sum.empty()) sum = Image(im->width(), im->height(), im->channels());
        for (size_t i = 0; i < sum.data().size() && i < im->data().size(); ++i)
            sum.data()[i] += float(mc.weights[k] * im->data()[i]);
    }
    c.wall_seconds = sw.wall_seconds();
    Image expected = base;
    for (float& v : expected.data())
        v = float(mc.base_weight * v);
    compare_judged(c, tol, sum, expected, Image(), images, prefix, notes);
    return c;
}

/// A method's image of a derived scene (metamorphic relations, break-point sweeps).
Expected<Image> render_derived(const Method& m, const Scene& s) {
    Expected<Options> opt = method_options(s, m, {});
    if (!opt) return opt.error();
    Expected<RenderResult> res = m.render(s, *opt);
    if (!res) return res.error();
    return std::move(res->image);
}

/// An oracle's image of a derived scene, rendered in its own work folder (`task` names it)
/// inside the staging folder.
Expected<Image> render_derived(const Oracle& o, const Scene& s, Quality quality,
                               const ImageWriter& images, const std::string& scene,
                               const std::string& task) {
    const TempPath work(images.root() / "work" / scene / task);
    if (Status st = make_folders(work.path()); !st) return st.error();
    Expected<Reference> ref = o.render(s, quality, work.path());
    if (!ref) return ref.error();
    return std::move(ref->image);
}

/// Whether a derived-scene check that lists `methods` (unset: every one) checks `name`.
bool lists(const std::optional<std::vector<std::string>>& methods, const std::string& name) {
    return !methods || std::find(methods->begin(), methods->end(), name) != methods->end();
}

/// The cell of oracle `name` when it ran and succeeded (else null: not in the plan, or its
/// failure is reported already).
const Reference* oracle_cell(const SceneWork& w, const std::string& name) {
    const auto fi = std::find_if(w.record.references.begin(), w.record.references.end(),
                                 [&](const ReferenceRecord& r) { return r.oracle == name; });
    if (fi == w.record.references.end() || !fi->ok) return nullptr;
    return &*w.refs[size_t(fi - w.record.references.begin())];
}

/// A listed subject without a base render on this scene (left out of [check], n.a., or its
/// render failed): said in the run's notes, never skipped without a word. `entry` names the check.
void note_unchecked(const SceneWork& w, const std::string& entry,
                    const std::optional<std::vector<std::string>>& methods,
                    const std::vector<std::string>& oracles, std::vector<std::string>& notes) {
    auto rendered = [&](const std::string& m) {
        return std::any_of(w.record.renders.begin(), w.record.renders.end(),
                           [&](const RenderRecord& r) { return r.method == m && r.ok; });
    };
    for (const std::string& m : methods.value_or(std::vector<std::string>{}))
        if (!rendered(m))
            notes.push_back(
                fmt::format("{}: {}: {} did not render this scene (see the plan and its "
                            "render row): not checked",
                            w.scene.name, entry, m));
    for (const std::string& o : oracles)
        if (!oracle_cell(w, o))
            notes.push_back(fmt::format("{}: {}: {} has no reference on this scene (see the plan "
                                        "and its reference row): not checked",
                                        w.scene.name, entry, o));
}

/// [[check.metamorphic]]: every relation for every method that rendered the scene and for each
/// oracle the relation lists (phase 4, after the cells, whose images are the bases).
void check_metamorphic(const Registry& registry, SceneWork& w, Quality quality, ImageWriter& images,
                       std::vector<std::string>& notes) {
    for (size_t k = 0; k < w.scene.check.metamorphic.size(); ++k) {
        const MetamorphicSpec& spec = w.scene.check.metamorphic[k];
        const MetamorphicCase mc = metamorphic_case(w.scene, spec);
        note_unchecked(w, "[[check.metamorphic]] " + spec.relation, spec.methods, spec.oracles,
                       notes);
        // Entry number in the name: two entries of one relation (x1024, x1/1024) keep both.
        auto prefix = [&](const std::string& subject) {
            return fmt::format("images/{}/{}-{}-{}", w.scene.name, subject, spec.relation, k + 1);
        };
        for (size_t i = 0; i < w.record.renders.size(); ++i) {
            const RenderRecord& r = w.record.renders[i];
            const Method* m = registry.method(r.method);
            if (!r.ok || !m || !lists(spec.methods, r.method)) continue;
            auto render = [&](const Scene& s) { return render_derived(*m, s); };
            w.record.comparisons.push_back(judge_relation(
                prefix(r.method), spec, mc, r.method, w.results[i].image, render, images, notes));
        }
        for (const std::string& name : spec.oracles) {
            const Oracle* o = registry.oracle(name);
            const Reference* base = oracle_cell(w, name);
            if (!o || !base) continue; // said by note_unchecked
            auto render = [&](const Scene& s) {
                return render_derived(*o, s, quality, images, w.scene.name, name + "-metamorphic");
            };
            w.record.comparisons.push_back(
                judge_relation(prefix(name), spec, mc, name, base->image, render, images, notes));
        }
    }
}

/// A failed comparison that is a statistical test of our Monte Carlo method (the tolerance is on
/// bias_z or fdr_fraction, as rejudge_on_noise judges, and the method has a seed knob): a fail
/// at a false-alarm rate is expected now and then, so it earns one re-run. Deterministic cells
/// (no seed, or a tolerance on an exact metric) are never re-run. Only our method is re-seeded:
/// an oracle's noise (Cycles, EEVEE) is cached under its own fixed seeds.
bool judged_on_noise(const Registry& registry, const SceneWork& w, const ComparisonRecord& c) {
    // A NaN or Inf pixel is a defect whatever the seed, never noise to re-roll.
    if (c.verdict != Verdict::fail || c.nonfinite_pixels > 0 ||
        (c.kind != "oracle" && c.kind != "cross"))
        return false;
    const auto tol = tolerance_for(w.scene, c.method, c.against);
    if (!tol || (tol->metric != "bias_z" && tol->metric != "fdr_fraction")) return false;
    const Method* m = registry.method(c.method);
    return m && find_knob(m->knobs(), "seed");
}

/// The run seed the method rendered the scene with (its knobs after the scene's settings).
Expected<uint64_t> run_seed(const Scene& scene, const Method& m) {
    Expected<Options> opts = method_options(scene, m, {});
    if (!opts) return opts.error();
    Expected<KnobValues> kv = knob_values(m, *opts);
    if (!kv) return kv.error();
    return uint64_t(kv->integer("seed"));
}

/// Judges c once more on a render with a fresh run seed: the seed knob + 1 (the streams of each
/// pixel and sample are derived from it, so every random number changes, and the re-run is as
/// reproducible as the first try). Both tries are kept (c.first_try). When they disagree the
/// cell is flaky and a warning, never a pass: a bound that fails now and then deserves a look,
/// but one failure at its false-alarm rate is not a regression. Two failures stay a failure.
/// The report's images are the re-run's; the scene keeps the first render for what follows.
void rerun_with_fresh_seed(const Registry& registry, SceneWork& w, const PlannedComparison& pc,
                           ComparisonRecord& c, ImageWriter& images,
                           std::vector<std::string>& notes) {
    const Method& m = *registry.method(c.method);
    const auto ri = std::find_if(w.record.renders.begin(), w.record.renders.end(),
                                 [&](const RenderRecord& r) { return r.method == c.method; });
    const size_t rix = size_t(ri - w.record.renders.begin());
    Expected<uint64_t> seed = run_seed(w.scene, m);
    if (!seed) {
        notes.push_back(seed.error().format());
        return;
    }
    const uint64_t fresh = (*seed + 1) & 0xffffffffu; // the knob is a 32-bit stream seed
    Expected<Options> opts = method_options(w.scene, m, {fmt::format("seed={}", fresh)});
    Expected<RenderResult> again =
        opts ? m.render(w.scene, *opts) : Expected<RenderResult>(opts.error());
    if (!again) {
        notes.push_back(fmt::format("{} {}: the re-run with run seed {} failed: {}", w.scene.name,
                                    c.method, fresh, again.error().format()));
        return;
    }
    const FirstTry first{c.verdict, c.value, c.reason, *seed, fresh};
    std::swap(w.results[rix], *again);
    ComparisonRecord second = compare_planned(w, pc, images, notes);
    std::swap(w.results[rix], *again);
    second.first_try = first;
    second.flaky = second.verdict == Verdict::pass || second.verdict == Verdict::warn;
    if (second.flaky) {
        second.reason =
            fmt::format("flaky: failed with run seed {} ({}), {} with run seed {}: {}", first.seed,
                        first.reason, verdict_name(second.verdict), fresh, second.reason);
        second.verdict = Verdict::warn;
    }
    c = std::move(second);
}

/// [[check.breakpoint]]: every sweep at this quality, for every method that rendered the scene
/// (or those listed) and each oracle listed, then the verdict of each expect_break entry.
void check_breakpoints(const Registry& registry, SceneWork& w, Quality quality,
                       const ImageWriter& images, std::vector<std::string>& notes) {
    for (const BreakpointSpec& spec : w.scene.check.breakpoints) {
        if (!spec.quality.empty() && spec.quality != quality_name(quality)) continue;
        note_unchecked(w, "[[check.breakpoint]] " + spec.name, spec.methods, spec.oracles, notes);
        BreakpointRecord rec = breakpoint_record(spec);
        for (size_t i = 0; i < w.record.renders.size(); ++i) {
            const RenderRecord& r = w.record.renders[i];
            const Method* m = registry.method(r.method);
            if (!r.ok || !m || !lists(spec.methods, r.method)) continue;
            const SweepRender at_float_render = [&](const Scene& s) {
                return render_derived(*m, at_float(s, r.method));
            };
            rec.curves.push_back(sweep_curve(
                w.scene, spec, r.method, false, w.results[i].image,
                [&](const Scene& s) { return render_derived(*m, s); },
                has_precision_knob(*m) ? &at_float_render : nullptr));
        }
        for (const std::string& name : spec.oracles) {
            const Oracle* o = registry.oracle(name);
            const Reference* base = oracle_cell(w, name);
            if (!o || !base) continue; // said by note_unchecked
            rec.curves.push_back(
                sweep_curve(w.scene, spec, name, true, base->image, [&](const Scene& s) {
                    return render_derived(*o, s, quality, images, w.scene.name,
                                          name + "-breakpoint");
                }));
        }
        for (const ExpectedBreak& e : spec.expect_break) {
            const auto c =
                std::find_if(rec.curves.begin(), rec.curves.end(),
                             [&](const BreakpointCurve& k) { return k.subject == e.subject; });
            w.record.comparisons.push_back(
                expect_break_verdict(rec, c == rec.curves.end() ? nullptr : &*c, e));
        }
        w.record.breakpoints.push_back(std::move(rec));
    }
}

/// Whether a [[check.study]] runs: at its quality (or any), when its method or oracle runs in
/// the plan.
bool study_runs(const SceneWork& w, const StudySpec& spec, Quality quality) {
    if (!spec.quality.empty() && spec.quality != quality_name(quality)) return false;
    if (spec.is_oracle)
        return std::any_of(w.plan.oracles.begin(), w.plan.oracles.end(),
                           [&](const PlannedOracle& o) { return o.name == spec.method && o.runs; });
    return std::any_of(w.plan.methods.begin(), w.plan.methods.end(),
                       [&](const PlannedMethod& m) { return m.name == spec.method && m.runs; });
}

void compare_scene(const Registry& registry, SceneWork& w, ImageWriter& images,
                   std::vector<std::string>& notes, Quality quality) {
    for (size_t i = 0; i < w.record.renders.size(); ++i) {
        const RenderRecord& r = w.record.renders[i];
        if (!r.ok) continue;
        auto probes = check_probes(w.scene, r.method, w.results[i].image);
        // A stress case's float - double column (the Stability section): one more render.
        const Method* m = registry.method(r.method);
        if (w.record.topic == "stress" && !probes.empty() && m && has_precision_knob(*m))
            set_float_differences(w.scene, w.results[i].image,
                                  render_derived(*m, at_float(w.scene, r.method)), probes);
        w.record.probes.insert(w.record.probes.end(), probes.begin(), probes.end());
    }
    for (const PlannedComparison& pc : w.plan.comparisons) {
        ComparisonRecord c = compare_planned(w, pc, images, notes);
        if (judged_on_noise(registry, w, c))
            rerun_with_fresh_seed(registry, w, pc, c, images, notes);
        w.record.comparisons.push_back(std::move(c));
    }
    calibrate_oracles(w, images, notes);
    check_metamorphic(registry, w, quality, images, notes);
    check_breakpoints(registry, w, quality, images, notes);
    // Error-vs-time studies the scene asks for, where their method or oracle runs in the plan.
    std::map<std::string, std::shared_ptr<const StudyTruth>> figure_truths;
    for (const StudySpec& spec : w.scene.check.studies) {
        if (!study_runs(w, spec, quality)) continue;
        w.record.studies.push_back(
            run_scene_study(registry, w, spec, quality,
                            spec.figure.empty() ? nullptr : &figure_truths[spec.figure]));
        if (spec.expect_order)
            w.record.comparisons.push_back(study_verdict(spec, w.record.studies.back()));
    }
    // Failures first, within a scene too.
    std::stable_sort(w.record.comparisons.begin(), w.record.comparisons.end(),
                     [](const ComparisonRecord& a, const ComparisonRecord& b) {
                         return verdict_rank(a.verdict) < verdict_rank(b.verdict);
                     });
}

/// An oracle that failed calibration anywhere in this run is untrusted: its comparisons with
/// our methods become warnings that say so.
void distrust_uncalibrated_oracles(RunRecord& run) {
    std::map<std::string, std::string> untrusted;
    for (const auto& s : run.scenes)
        for (const auto& c : s.comparisons)
            if (c.kind == "calibration" && c.verdict == Verdict::fail && !untrusted.count(c.method))
                untrusted[c.method] = fmt::format("{} ({})", s.name, c.reason);
    for (auto& s : run.scenes)
        for (auto& c : s.comparisons)
            if (c.kind == "oracle" && untrusted.count(c.against) &&
                (c.verdict == Verdict::fail || c.verdict == Verdict::pass)) {
                c.reason = fmt::format("{} [oracle '{}' is untrusted: it failed calibration on {}]",
                                       c.reason, c.against, untrusted.at(c.against));
                if (c.verdict == Verdict::fail) c.verdict = Verdict::warn;
            }
}

/// Runs a sparkline shows: four weeks of nightlies, 4 px a run in the report's trend column.
constexpr int k_trend_runs = 20;

/// What the history holds before this run is appended (the trends end at the previous run), for
/// the report. A history that cannot be read still takes the run; the report says why it has
/// no trends.
ReportHistory report_history(const fs::path& db, const RunRecord& run) {
    ReportHistory history;
    std::error_code ec;
    if (!fs::exists(db, ec)) return history; // the first run
    Expected<HistoryTrends> t = read_history(db, k_trend_runs, HistoryRuns::validate);
    if (!t) {
        history.note = "The history could not be read: " + t.error().format();
        return history;
    }
    history.changes = changes_since_last(*t, run);
    history.trends = std::move(*t);
    return history;
}

/// Phase 5: index.html and junit.xml into the staging folder and the --junit copy beside its
/// target; then, with interrupts held off, the history first (one transaction, its run id goes
/// into results.json; a shard has none), the report swap second, the --junit rename last. Any
/// failure before the swap leaves the previous report and history as they were.
Status publish(const SuiteOptions& o, const RunRecord& run, const std::vector<std::string>& notes,
               StagedFolder& staging, const nlohmann::json& extra = nlohmann::json::object()) {
    const std::string junit_text = render_junit(run);
    const ReportHistory history = report_history(o.history, run);
    if (Status s =
            write_text_atomic(staging.path() / "index.html", render_html(run, notes, history));
        !s)
        return s;
    if (Status s = write_text_atomic(staging.path() / "junit.xml", junit_text); !s) return s;
    std::optional<TempPath> junit;
    if (o.junit) {
        junit.emplace(o.junit->string() + fmt::format(".tmp{}", ::getpid()));
        if (Status s = write_text(junit->path(), junit_text); !s) return s;
    }
    const InterruptDeferral defer;
    std::optional<int64_t> id;
    if (!o.shard) {
        Expected<int64_t> appended = append_history(o.history, run);
        if (!appended) return appended.error();
        id = *appended;
    }
    Status s = write_text_atomic(staging.path() / "results.json", results_json(run, id, extra));
    if (s) s = staging.commit();
    if (!s) {
        Diagnostic d = s.error();
        if (!id) return d;
        if (Status undo = remove_history_run(o.history, *id); !undo)
            d.notes.push_back(fmt::format("the history keeps run {}, which no report shows: {}",
                                          *id, undo.error().format()));
        return d;
    }
    if (junit) {
        std::error_code ec;
        fs::rename(junit->path(), *o.junit, ec);
        if (ec)
            return io_error(o.junit->string(),
                            "cannot move into place (the report and history are written): " +
                                ec.message());
        junit->release();
    }
    return Ok{};
}

/// What a scene is expected to cost, for the shard balance: its recorded seconds, or its
/// cells (renders and references) at the recorded seconds a cell (1 s without a record: the
/// count alone then balances).
std::vector<ShardItem> shard_items(const std::vector<SceneWork>& work,
                                   const std::map<std::string, double>& seconds) {
    double known_seconds = 0.0, known_cells = 0.0;
    auto cells = [](const SceneWork& w) {
        return double(w.record.renders.size() + w.record.references.size());
    };
    for (const SceneWork& w : work)
        if (const auto it = seconds.find(w.scene.name); it != seconds.end()) {
            known_seconds += it->second;
            known_cells += cells(w);
        }
    const double per_cell =
        known_cells > 0 && known_seconds > 0 ? known_seconds / known_cells : 1.0;
    std::vector<ShardItem> items;
    for (const SceneWork& w : work) {
        const auto it = seconds.find(w.scene.name);
        items.push_back({w.scene.name, it != seconds.end() ? it->second : cells(w) * per_cell});
    }
    return items;
}

/// --shard: keeps this shard's scenes in `work` and returns what results.json records of the
/// shard (shard.h): its number, the whole run's scenes in order, and what balanced it.
Expected<nlohmann::json> keep_shard(const SuiteOptions& o, std::vector<SceneWork>& work) {
    std::map<std::string, double> seconds;
    std::string basis = "cells per scene";
    std::error_code ec;
    if (o.balance_by_history && fs::exists(o.history, ec)) {
        Expected<std::map<std::string, double>> s =
            scene_seconds(o.history, quality_name(o.quality));
        if (!s) return s.error();
        seconds = std::move(*s);
        basis = fmt::format("run times in {} ({} of {} scenes recorded)", o.history.string(),
                            seconds.size(), work.size());
    } else if (o.balance_by_history) {
        basis = fmt::format("cells per scene ({} has no run yet)", o.history.string());
    }
    const std::vector<int> shard = assign_shards(shard_items(work, seconds), o.shard->count);
    nlohmann::json names = nlohmann::json::array();
    std::vector<SceneWork> kept;
    for (size_t k = 0; k < work.size(); ++k) {
        names.push_back(work[k].scene.name);
        if (shard[k] == o.shard->index) kept.push_back(std::move(work[k]));
    }
    print_error(fmt::format("shard {}/{}: {} of {} scene(s), balanced by {}\n", o.shard->index + 1,
                            o.shard->count, kept.size(), work.size(), basis));
    work = std::move(kept);
    return nlohmann::json{{"index", o.shard->index + 1},
                          {"count", o.shard->count},
                          {"scenes", names},
                          {"balanced_by", basis}};
}

void print_summary(const RunRecord& run, const SuiteOptions& options,
                   const char* verb = "validate") {
    const auto t = run.totals();
    std::fprintf(stderr,
                 "crosslight %s: %zu scene(s), %d pass, %d warn, %d fail, %d n.a., %d error "
                 "in %.1f s\n",
                 verb, run.scenes.size(), t.at("pass"), t.at("warn"), t.at("fail"), t.at("n.a."),
                 t.at("error"), run.wall_seconds);
    for (const auto& s : run.scenes) {
        for (const auto& c : s.comparisons)
            if (c.verdict == Verdict::fail || c.verdict == Verdict::error)
                print_error(fmt::format("  {} {}: {} vs {}: {}\n", verdict_name(c.verdict), s.name,
                                        c.method, c.against, c.reason));
        for (const auto& p : s.probes)
            if (!p.pass)
                print_error(fmt::format("  fail {}: {} probe ({}, {}): got {:.7g} {:.7g} {:.7g}, "
                                        "expected {:.7g} {:.7g} {:.7g}\n",
                                        s.name, p.method, p.x, p.y, p.got[0], p.got[1], p.got[2],
                                        p.expected[0], p.expected[1], p.expected[2]));
    }
    print_error(fmt::format("report: {}\nhistory: {}\n",
                            (fs::absolute(options.out) / "index.html").string(),
                            options.shard ? std::string("none (crosslight merge appends the run)")
                                          : fs::absolute(options.history).string()));
}

} // namespace

Expected<std::vector<fs::path>> collect_scene_files(const std::vector<fs::path>& inputs) {
    std::vector<fs::path> files;
    for (const fs::path& in : inputs) {
        std::error_code ec;
        if (fs::is_directory(in, ec)) {
            std::vector<fs::path> found;
            for (auto it = fs::recursive_directory_iterator(in, ec); !ec && it != fs::end(it);
                 it.increment(ec))
                if (it->is_regular_file() && it->path().extension() == ".toml")
                    found.push_back(it->path());
            if (ec) return io_error(in.string(), "cannot list the folder: " + ec.message());
            if (found.empty())
                return make_error(SourceLoc{in.string(), 0, 0},
                                  fmt::format("no scene files in {}", in.string()));
            std::sort(found.begin(), found.end());
            files.insert(files.end(), found.begin(), found.end());
        } else if (fs::is_regular_file(in, ec)) {
            files.push_back(in);
        } else {
            return make_error(SourceLoc{in.string(), 0, 0}, "no such scene file or folder");
        }
    }
    for (const fs::path& f : files)
        if (!is_valid_utf8(f.string()))
            return make_error(
                SourceLoc{f.string(), 0, 0},
                "the scene's path is not UTF-8: rename it (reports and JSON carry UTF-8 only)");
    return files;
}

fs::path golden_path(const fs::path& scene_file, const std::string& scene_name,
                     const std::string& method) {
    return scene_file.parent_path() / "golden" / (scene_name + "." + method + ".exr");
}

int run_validate(const Registry& registry, const SuiteOptions& options) {
    Stopwatch total_time;
    RunRecord run;
    run.started = utc_now();
    run.command = options.command_line;
    run.quality = quality_name(options.quality);
    run.host = host_name();
    run.version = CROSSLIGHT_VERSION;
    auto fail = [](const Diagnostic& d) {
        print_error(d.format());
        return exit_code(d.kind);
    };

    // 1. Inputs, outputs and scenes: anything wrong stops the run before anything is written.
    const std::vector<fs::path> inputs =
        options.inputs.empty() ? std::vector<fs::path>{"scenes"} : options.inputs;
    auto files = collect_scene_files(inputs);
    if (!files) return fail(files.error());
    if (Status s = check_run_outputs(options, inputs); !s) return fail(s.error());
    std::optional<std::vector<SceneWork>> work = load_scenes(registry, *files);
    if (!work) return 2;
    // Every shard loads and plans every scene: a bad scene stops each of them alike.
    nlohmann::json extra = nlohmann::json::object();
    if (options.shard) {
        Expected<nlohmann::json> shard = keep_shard(options, *work);
        if (!shard) return fail(shard.error());
        extra["shard"] = std::move(*shard);
    }

    // 2. Staging folder beside the output: swapped in only when complete, removed otherwise.
    auto staging = StagedFolder::create(options.out);
    if (!staging) return fail(staging.error());
    ImageWriter images((*staging)->path());

    // 3. Cells; 4. comparisons.
    run_cells(registry, options, run, *work, images);
    std::vector<std::string> notes;
    for (SceneWork& w : *work) {
        if (!images.failed()) compare_scene(registry, w, images, notes, options.quality);
        run.scenes.push_back(std::move(w.record));
    }
    // The oracles' work folders (cells and metamorphic renders): each render removed its own;
    // their parents go once both phases are done, inside the staging folder only.
    std::error_code ec;
    fs::remove_all(images.root() / "work", ec);
    if (images.failed()) {
        for (const Diagnostic& d : images.errors())
            print_error(d.format());
        std::fprintf(
            stderr,
            "crosslight: the report could not be written; the previous report and the history "
            "are unchanged\n");
        return 2;
    }
    // A shard sees only its scenes' calibrations: the merge distrusts over all of them.
    if (!options.shard) distrust_uncalibrated_oracles(run);
    run.finished = utc_now();
    run.wall_seconds = total_time.wall_seconds();
    if (options.shard) extra["notes"] = notes;

    // 5. Outputs: history, then the report swap, then the --junit copy.
    if (Status s = publish(options, run, notes, **staging, extra); !s) return fail(s.error());
    print_summary(run, options);
    return run.exit_code();
}

namespace {

/// One shard's report folder as `crosslight merge` reads it.
struct ShardReport {
    fs::path dir;
    RunRecord run;
    int index = 0, count = 0;          ///< 1-based, as --shard I/N
    std::vector<std::string> scenes;   ///< the whole run's, in order
    std::vector<std::string> notes;    ///< the report notes of the shard
    std::set<std::string> with_curves; ///< scenes whose study or break-point curves stay there
};

Diagnostic shard_error(const fs::path& dir, const std::string& message) {
    return make_error(SourceLoc{(dir / "results.json").string(), 0, 0}, "merge: " + message);
}

/// The shard fields of results.json (keep_shard), and the scenes whose curves are not merged.
Status read_shard_fields(const nlohmann::json& j, ShardReport& r) {
    try {
        const nlohmann::json& sh = j.at("shard");
        r.index = sh.at("index").get<int>();
        r.count = sh.at("count").get<int>();
        r.scenes = sh.at("scenes").get<std::vector<std::string>>();
        r.notes = j.value("notes", std::vector<std::string>{});
        for (const auto& sc : j.at("scenes"))
            if (!sc.value("studies", nlohmann::json::array()).empty())
                r.with_curves.insert(sc.at("name").get<std::string>());
        for (const auto& b : j.value("breakpoints", nlohmann::json::array()))
            r.with_curves.insert(b.at("scene").get<std::string>());
    } catch (const nlohmann::json::exception& e) {
        return shard_error(r.dir, std::string("its shard record is malformed: ") + e.what());
    }
    return Ok{};
}

Expected<ShardReport> read_shard(const fs::path& dir) {
    ShardReport r;
    r.dir = dir;
    const fs::path file = dir / "results.json";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return make_error(SourceLoc{dir.string(), 0, 0}, "merge: no such shard report folder");
    std::ifstream f(file);
    if (!f)
        return io_error(file.string(), std::string("merge: cannot read: ") + std::strerror(errno) +
                                           " (did the shard finish?)");
    nlohmann::json j;
    try {
        f >> j;
    } catch (const nlohmann::json::exception& e) {
        return io_error(file.string(), std::string("merge: not JSON: ") + e.what());
    }
    std::optional<RunRecord> run = run_from_json(j);
    if (!run) return shard_error(dir, "not a crosslight results file");
    if (!j.contains("shard"))
        return shard_error(dir, "not a shard's report (validate --shard I/N makes those)");
    r.run = std::move(*run);
    if (Status s = read_shard_fields(j, r); !s) return s.error();
    return r;
}

/// The shards are one run: the same count, scenes, quality and version; each of 1..N once; and
/// every scene in exactly one of them (else they were balanced on different histories).
Status check_shards(const std::vector<ShardReport>& shards) {
    const ShardReport& first = shards.front();
    std::map<int, const ShardReport*> by_index;
    for (const ShardReport& r : shards) {
        if (r.count != first.count || r.scenes != first.scenes ||
            r.run.quality != first.run.quality || r.run.version != first.run.version)
            return shard_error(
                r.dir, fmt::format("shard {}/{} is not of the run of {} (shard {}/{}): "
                                   "the scene set, quality or version differ",
                                   r.index, r.count, first.dir.string(), first.index, first.count));
        if (const auto seen = by_index.find(r.index); seen != by_index.end())
            return shard_error(r.dir, fmt::format("shard {}/{} is given twice (also {})", r.index,
                                                  r.count, seen->second->dir.string()));
        by_index[r.index] = &r;
    }
    for (int i = 1; i <= first.count; ++i)
        if (!by_index.count(i))
            return make_error(SourceLoc{"<command line>", 0, 0},
                              fmt::format("merge: shard {}/{} is missing", i, first.count));
    std::map<std::string, const ShardReport*> owner;
    for (const ShardReport& r : shards)
        for (const SceneRecord& sc : r.run.scenes) {
            const bool listed =
                std::find(first.scenes.begin(), first.scenes.end(), sc.name) != first.scenes.end();
            if (!listed || owner.count(sc.name))
                return shard_error(
                    r.dir, fmt::format("scene '{}' is {}: were the shards balanced on different "
                                       "histories?",
                                       sc.name, listed ? "in two shards" : "not in the run"));
            owner[sc.name] = &r;
        }
    for (const std::string& name : first.scenes)
        if (!owner.count(name))
            return make_error(
                SourceLoc{"<command line>", 0, 0},
                fmt::format("merge: scene '{}' is in no shard: were the shards balanced on "
                            "different histories?",
                            name));
    return Ok{};
}

/// Each shard's images of its scenes (REPORT/images/SCENE) into the staging folder.
Status copy_shard_images(const std::vector<ShardReport>& shards, const fs::path& staging) {
    for (const ShardReport& r : shards)
        for (const SceneRecord& sc : r.run.scenes) {
            const fs::path from = r.dir / "images" / sc.name;
            std::error_code ec;
            if (!fs::exists(from, ec)) continue; // a scene whose cells all failed has none
            if (Status s = make_folders(staging / "images"); !s) return s;
            fs::copy(from, staging / "images" / sc.name, fs::copy_options::recursive, ec);
            if (ec)
                return io_error(from.string(), "merge: cannot copy the images: " + ec.message());
        }
    return Ok{};
}

/// The shards as the one run they are: scenes in the run's order, the distrust of oracles that
/// failed calibration applied over all of them, the longest shard's time as the run's.
RunRecord merged_run(std::vector<ShardReport>& shards, const std::string& command_line,
                     std::vector<std::string>& notes) {
    RunRecord run;
    const ShardReport& first = shards.front();
    run.command = command_line;
    run.quality = first.run.quality;
    run.version = first.run.version;
    run.started = first.run.started;
    std::set<std::string> hosts;
    std::map<std::string, SceneRecord> scenes;
    for (ShardReport& r : shards) {
        run.started = std::min(run.started, r.run.started); // ISO 8601 UTC sorts as text
        run.finished = std::max(run.finished, r.run.finished);
        run.wall_seconds = std::max(run.wall_seconds, r.run.wall_seconds);
        hosts.insert(r.run.host);
        notes.insert(notes.end(), r.notes.begin(), r.notes.end());
        for (const std::string& name : r.with_curves)
            notes.push_back(fmt::format("{}: its study and break-point curves are in the shard "
                                        "report {} (the merge keeps their verdicts)",
                                        name, (r.dir / "index.html").string()));
        for (SceneRecord& sc : r.run.scenes)
            scenes[sc.name] = std::move(sc);
    }
    run.host = fmt::format("{}", fmt::join(hosts, ","));
    for (const std::string& name : first.scenes)
        run.scenes.push_back(std::move(scenes.at(name)));
    distrust_uncalibrated_oracles(run);
    return run;
}

} // namespace

int run_merge(const MergeOptions& options) {
    auto fail = [](const Diagnostic& d) {
        print_error(d.format());
        return exit_code(d.kind);
    };
    if (options.shards.empty())
        return fail(make_error(SourceLoc{"<command line>", 0, 0}, "merge: no shard reports given"));
    std::vector<ShardReport> shards;
    for (const fs::path& dir : options.shards) {
        Expected<ShardReport> r = read_shard(dir);
        if (!r) return fail(r.error());
        shards.push_back(std::move(*r));
    }
    if (Status s = check_shards(shards); !s) return fail(s.error());
    SuiteOptions o;
    o.out = options.out;
    o.junit = options.junit;
    o.history = options.history;
    if (Status s = check_run_outputs(o, options.shards); !s) return fail(s.error());
    auto staging = StagedFolder::create(options.out);
    if (!staging) return fail(staging.error());
    if (Status s = copy_shard_images(shards, (*staging)->path()); !s) return fail(s.error());
    std::vector<std::string> notes;
    const RunRecord run = merged_run(shards, options.command_line, notes);
    nlohmann::json from = nlohmann::json::array();
    for (const fs::path& dir : options.shards)
        from.push_back(dir.string());
    if (Status s = publish(o, run, notes, **staging, {{"merged_from", from}}); !s)
        return fail(s.error());
    print_summary(run, o, "merge");
    return run.exit_code();
}

} // namespace cl
