#include "reports/suite/study.h"

#include "core/image/image_io.h"
#include "core/scene/loader.h"
#include "core/scene/planner.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/junit.h"
#include "reports/suite/outputs.h"
#include "reports/suite/plot.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::optional<double> parse_number(const std::string& s) {
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::string knob_of(const std::string& kv) {
    return kv.substr(0, kv.find('='));
}
std::string value_of(const std::string& kv) {
    return kv.substr(kv.find('=') + 1);
}

/// Seeds of the truth: far from the points' seeds 0..S-1, so the truth's noise is
/// independent of every point's (the same Sobol scramble would correlate them).
constexpr int k_truth_seed = 1 << 20;

struct Sweep {
    std::vector<std::string> axes;
    std::vector<std::vector<std::string>> values; ///< per axis
    std::vector<std::vector<std::string>> combos; ///< product, each "knob=value" per axis
};

Expected<Sweep> expand_sweeps(const std::vector<std::string>& sweeps) {
    Sweep s;
    s.combos = {{}};
    for (const auto& sw : sweeps) {
        const auto eq = sw.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 >= sw.size())
            return make_error(SourceLoc{"<command line>", 0, 0},
                              fmt::format("--sweep '{}': expected knob=v1,v2,...", sw));
        const std::string knob = sw.substr(0, eq);
        if (std::find(s.axes.begin(), s.axes.end(), knob) != s.axes.end())
            return make_error(SourceLoc{"<command line>", 0, 0},
                              fmt::format("knob '{}' is swept twice", knob));
        std::vector<std::string> values;
        for (size_t b = eq + 1; b <= sw.size();) {
            const size_t e = std::min(sw.find(',', b), sw.size());
            if (e > b) values.push_back(sw.substr(b, e - b));
            b = e + 1;
        }
        std::vector<std::vector<std::string>> next;
        for (const auto& c : s.combos)
            for (const auto& v : values) {
                auto n = c;
                n.push_back(knob + "=" + v);
                next.push_back(n);
            }
        s.combos = std::move(next);
        s.axes.push_back(knob);
        s.values.push_back(std::move(values));
    }
    return s;
}

bool has_knob(const Method& m, const std::string& name) {
    const auto k = m.knobs();
    return std::any_of(k.begin(), k.end(), [&](const Knob& x) { return x.name == name; });
}

/// The index of the rendered point that is most accurate by its knobs' declarations: the
/// highest value of the cost axes (raising them buys accuracy), the first cost axis first; the
/// last rendered point among equals (and when no axis is a cost axis).
/// The point of the highest accuracy-for-cost knob values (declared knobs only; otherwise, or
/// for an oracle's settings, the last point that rendered).
std::optional<size_t> most_accurate_point(const std::vector<Knob>& knobs, const Sweep& sweep,
                                          const std::vector<std::vector<Image>>& images) {
    auto accuracy = [&](size_t i) {
        std::vector<double> key;
        for (size_t a = 0; a < sweep.axes.size(); ++a) {
            const Knob* k = find_knob(knobs, sweep.axes[a]);
            if (!k || !k->cost_axis) continue;
            const auto v = parse_number(value_of(sweep.combos[i][a]));
            key.push_back(v ? *v : -INFINITY); // a word ("scene") ranks below every number
        }
        return key;
    };
    std::optional<size_t> best;
    for (size_t i = 0; i < images.size(); ++i)
        if (!images[i].empty() && (!best || accuracy(i) >= accuracy(*best))) best = i;
    return best;
}

bool names_knob(const std::vector<std::string>& kvs, const std::string& knob) {
    return std::any_of(kvs.begin(), kvs.end(),
                       [&](const std::string& kv) { return knob_of(kv) == knob; });
}

Image mean_of(const Image& a, const Image& b) {
    Image m = a;
    for (size_t k = 0; k < m.data().size(); ++k)
        m.data()[k] = 0.5f * (a.data()[k] + b.data()[k]);
    return m;
}

double rmse_between(const Image& a, const Image& b, const Image& mask) {
    CompareOptions co;
    co.mask = mask;
    co.maps = false;
    auto c = compare_images(a, b, co);
    return c ? c->metrics.at("rmse") : NAN;
}

/// The mean of two independent renders has half the RMSE between them as its own RMSE:
/// Var[(a+b)/2] = s^2/2 and E|a-b|^2 = 2 s^2, so rms((a+b)/2 - truth) = rms(a-b)/2.
void set_two_seed_truth(StudyTruth& t, const Image& a, const Image& b) {
    t.rmse = rmse_between(a, b, t.mask) / 2;
    t.image = mean_of(a, b);
    t.how = "half the RMSE between its two seeds (the truth is their mean)";
}

/// One timed render of a study's subject: its image(s), one per seed it rendered.
struct SubjectRun {
    std::vector<Image> images;
    double wall_seconds = NAN, cpu_seconds = NAN;
};

/// Whose error a study measures. A method renders one seed per call; an oracle renders the
/// scene with the study's settings as its [check.settings.ORACLE], fresh (an uncached twin of
/// the registry's oracle: a cached reference has no time to measure), and returns every seed
/// the oracle renders at that quality.
class Subject {
  public:
    virtual ~Subject() = default;
    virtual std::string name() const = 0;
    /// Whether the study gives each point its own seeds (a method with a `seed` knob).
    virtual bool takes_seeds() const = 0;
    virtual Status check(const std::vector<std::string>& sets) const = 0;
    /// `seed` < 0: none given (the subject's own).
    virtual Expected<SubjectRun> render(const std::vector<std::string>& sets, int seed) const = 0;
    virtual std::string clock() const = 0;
    /// The method, whose knob declarations type the axes; null for an oracle.
    virtual const Method* method() const { return nullptr; }
};

class MethodSubject final : public Subject {
  public:
    MethodSubject(const Method& m, const Scene& scene) : m_method(m), m_scene(scene) {}
    std::string name() const override { return m_method.name(); }
    bool takes_seeds() const override { return has_knob(m_method, "seed"); }
    Status check(const std::vector<std::string>& sets) const override {
        if (auto opt = method_options(m_scene, m_method, sets); !opt) return opt.error();
        return Ok{};
    }
    Expected<SubjectRun> render(const std::vector<std::string>& sets, int seed) const override {
        std::vector<std::string> all = sets;
        if (seed >= 0 && !names_knob(sets, "seed")) all.push_back(fmt::format("seed={}", seed));
        Expected<Options> opt = method_options(m_scene, m_method, all);
        if (!opt) return opt.error();
        Expected<RenderResult> r = m_method.render(m_scene, *opt);
        if (!r) return r.error();
        SubjectRun run;
        run.images.push_back(std::move(r->image));
        run.wall_seconds = r->wall_seconds;
        run.cpu_seconds = r->cpu_seconds;
        return run;
    }
    std::string clock() const override { return "wall time of the method's render()"; }
    const Method* method() const override { return &m_method; }

  private:
    const Method& m_method;
    const Scene& m_scene;
};

class OracleSubject final : public Subject {
  public:
    OracleSubject(std::unique_ptr<Registry> uncached, const Oracle& o, const Scene& scene,
                  Quality q)
        : m_registry(std::move(uncached)), m_oracle(o), m_scene(scene), m_quality(q) {}
    std::string name() const override { return m_oracle.name(); }
    bool takes_seeds() const override { return false; }
    Status check(const std::vector<std::string>& sets) const override {
        return m_oracle.check_settings(settings_with(sets));
    }
    Expected<SubjectRun> render(const std::vector<std::string>& sets, int) const override {
        Scene scene = m_scene;
        scene.check.settings[m_oracle.name()] = settings_with(sets);
        const TempPath work(fs::temp_directory_path() /
                            fmt::format("crosslight-study-{}-{}", ::getpid(), m_oracle.name()));
        if (Status s = make_folders(work.path()); !s) return s.error();
        Expected<Reference> ref = m_oracle.render(scene, m_quality, work.path());
        if (!ref) return ref.error();
        SubjectRun run;
        run.images.push_back(std::move(ref->image));
        if (ref->second_seed) run.images.push_back(std::move(*ref->second_seed));
        const Provenance& p = ref->provenance;
        run.wall_seconds = p.render_seconds > 0 ? p.render_seconds : p.wall_seconds;
        if (p.render_seconds <= 0) m_whole_run = true;
        return run;
    }
    std::string clock() const override {
        return m_whole_run
                   ? fmt::format("{}'s whole run, start-up included (it reports no render clock)",
                                 m_oracle.name())
                   : fmt::format("{}'s own render clock per image, without its start-up and scene "
                                 "build",
                                 m_oracle.name());
    }

  private:
    std::map<std::string, SettingValue> settings_with(const std::vector<std::string>& sets) const {
        std::map<std::string, SettingValue> out;
        if (auto it = m_scene.check.settings.find(m_oracle.name());
            it != m_scene.check.settings.end())
            out = it->second;
        for (const auto& kv : sets)
            out[knob_of(kv)] = SettingValue{value_of(kv), {"<study>", 0, 0}};
        return out;
    }
    std::unique_ptr<Registry> m_registry; ///< owns m_oracle
    const Oracle& m_oracle;
    const Scene& m_scene;
    Quality m_quality;
    mutable bool m_whole_run = false;
};

Expected<std::unique_ptr<Subject>> make_subject(const Registry& registry, const Scene& scene,
                                                const StudyRequest& o) {
    const SourceLoc where{"<command line>", 0, 0};
    if (o.is_oracle) {
        OracleConfig config = registry.config;
        config.cache_root.clear(); // every point is a fresh, timed render
        auto uncached = std::make_unique<Registry>(make_registry(config));
        const Oracle* oracle = uncached->oracle(o.method);
        if (!oracle) return make_error(where, fmt::format("unknown oracle '{}'", o.method));
        if (auto r = oracle_unsupported(*oracle, scene); !r.empty())
            return make_error(SourceLoc{scene.file.string(), 0, 0},
                              fmt::format("oracle '{}' cannot render this scene: {}", o.method,
                                          fmt::join(r, "; ")));
        const Oracle& ref = *oracle;
        return std::unique_ptr<Subject>(
            std::make_unique<OracleSubject>(std::move(uncached), ref, scene, o.quality));
    }
    const Method* m = registry.method(o.method);
    if (!m) return make_error(where, fmt::format("unknown method '{}'", o.method));
    if (auto r = m->unsupported(scene); !r.empty())
        return make_error(
            SourceLoc{scene.file.string(), 0, 0},
            fmt::format("method '{}' cannot render this scene: {}", o.method, fmt::join(r, "; ")));
    return std::unique_ptr<Subject>(std::make_unique<MethodSubject>(*m, scene));
}

/// The subject's own reference at the truth settings; two seeds when it has them (its seed
/// knob, or the oracle's second seed).
Expected<StudyTruth> subject_truth(const Subject& subject, const StudyRequest& o) {
    std::vector<std::string> all = o.sets;
    all.insert(all.end(), o.truth_sets.begin(), o.truth_sets.end());
    const bool seeded = subject.takes_seeds() && !names_knob(all, "seed");
    StudyTruth t;
    t.name = fmt::format("{} at {} (the {}'s own reference)", subject.name(),
                         fmt::join(o.truth_sets, " "), o.is_oracle ? "oracle" : "method");
    std::vector<Image> images;
    for (int s = 0; s < (seeded ? 2 : 1); ++s) {
        Expected<SubjectRun> r = subject.render(all, seeded ? k_truth_seed + s : -1);
        if (!r) return r.error();
        for (auto& im : r->images)
            images.push_back(std::move(im));
    }
    if (images.size() >= 2) {
        set_two_seed_truth(t, images[0], images[1]);
    } else {
        t.image = std::move(images[0]);
        t.how = "not estimated: one deterministic render at a finer setting; no point is marked "
                "truth-limited";
    }
    return t;
}

/// A truth oracle's reference: its own error from its second seed, 0 for a closed form.
StudyTruth oracle_truth(const Reference& ref, const std::string& name) {
    StudyTruth t;
    t.name = name;
    t.mask = ref.mask;
    if (ref.second_seed && ref.second_seed->same_shape(ref.image)) {
        set_two_seed_truth(t, ref.image, *ref.second_seed);
    } else {
        t.image = ref.image;
        if (name.rfind("analytic", 0) == 0) {
            t.rmse = 0.0;
            t.how = "a closed form, exact but for its float32 storage";
        } else {
            t.how = "not estimated: the oracle gives one deterministic render";
        }
    }
    return t;
}

/// The truth of a study, or nothing when none runs (the last point then stands in).
Expected<std::optional<StudyTruth>> study_truth(const Registry& registry, const Scene& scene,
                                                const Subject& subject, const StudyRequest& o,
                                                const Sweep& sweep, const Reference* plan_truth) {
    if (!o.truth_sets.empty()) {
        auto t = subject_truth(subject, o);
        if (!t) return t.error();
        return std::optional<StudyTruth>(std::move(*t));
    }
    Expected<Plan> plan = make_plan(scene, registry.method_list(), registry.candidates(scene));
    if (!plan) return plan.error();
    const Oracle* oracle = plan->truth.empty() ? nullptr : registry.oracle(plan->truth);
    if (!oracle) return std::optional<StudyTruth>();
    // Sweeping a method's pixel samples changes what a pixel means (centre value -> pixel
    // integral), so the truth is the pixel integral then: the scene rendered with the largest
    // swept count. (An oracle's samples are its own paths per pixel, not the image's.)
    Scene truth_scene = scene;
    for (size_t a = 0; a < sweep.axes.size() && !o.is_oracle; ++a)
        if (sweep.axes[a] == "samples")
            for (const auto& v : sweep.values[a])
                if (auto n = parse_number(v))
                    truth_scene.image.samples = std::max(truth_scene.image.samples, int(*n));
    if (plan_truth && truth_scene.image.samples == scene.image.samples)
        return std::optional<StudyTruth>(oracle_truth(*plan_truth, oracle->name()));
    Expected<Reference> ref = [&]() -> Expected<Reference> {
        const TempPath work(fs::temp_directory_path() /
                            fmt::format("crosslight-study-{}", ::getpid()));
        if (Status s = make_folders(work.path()); !s) return s.error();
        return oracle->render(truth_scene, Quality::full, work.path());
    }();
    if (!ref) return ref.error();
    const std::string name = truth_scene.image.samples == scene.image.samples
                                 ? oracle->name()
                                 : fmt::format("{} (pixel integral: {} samples)", oracle->name(),
                                               truth_scene.image.samples);
    return std::optional<StudyTruth>(oracle_truth(*ref, name));
}

/// Renders one point: `seeds` seeds (when the subject takes them), each `repeat` times.
/// Returns the first image of each seed (an oracle may render several seeds per call);
/// repeats must reproduce it bit for bit (noted if not).
std::vector<Image> render_point(const Subject& subject, const std::vector<std::string>& sets,
                                int seeds, int repeat, StudyPoint& p) {
    std::vector<Image> images;
    std::vector<double> walls, cpus;
    for (int s = 0; s < seeds; ++s) {
        std::vector<Image> first;
        for (int r = 0; r < repeat; ++r) {
            Expected<SubjectRun> res = subject.render(sets, subject.takes_seeds() ? s : -1);
            if (!res) {
                p.error = res.error().format();
                return {};
            }
            for (size_t k = 0; k < res->images.size(); ++k)
                p.runs.push_back({s + int(k), r, res->wall_seconds, res->cpu_seconds});
            walls.push_back(res->wall_seconds);
            if (std::isfinite(res->cpu_seconds)) cpus.push_back(res->cpu_seconds);
            if (r == 0) {
                first = std::move(res->images);
            } else if ((res->images.empty() || first.empty() ||
                        res->images[0].data() != first[0].data()) &&
                       p.note.empty()) {
                p.note = fmt::format(
                    "repeat {} of seed {} differs from its first run: the renderer is not "
                    "deterministic for a fixed seed",
                    r, s);
            }
        }
        for (auto& im : first)
            images.push_back(std::move(im));
    }
    p.seconds = summarize_times(walls);
    p.cpu_seconds = cpus.empty() ? NAN : summarize_times(cpus).median;
    return images;
}

/// Errors of each seed's image against the truth; the point's error is their mean.
void measure_point(StudyPoint& p, const std::vector<Image>& images, const StudyTruth& truth) {
    std::vector<double> rmse, mean_rel, max_rel;
    for (size_t s = 0; s < images.size(); ++s) {
        CompareOptions co;
        co.mask = truth.mask;
        co.maps = false;
        auto cmp = compare_images(images[s], truth.image, co);
        if (!cmp) {
            p.error = cmp.error().format();
            return;
        }
        rmse.push_back(cmp->metrics.at("rmse"));
        mean_rel.push_back(cmp->metrics.at("mean_rel"));
        max_rel.push_back(cmp->metrics.at("max_rel"));
        for (auto& run : p.runs)
            if (run.seed == int(s)) {
                run.rmse = rmse.back();
                run.mean_rel = mean_rel.back();
                run.max_rel = max_rel.back();
            }
    }
    const MeanSpread r = mean_spread(rmse);
    p.rmse = r.mean;
    p.spread = r.spread;
    p.mean_rel = mean_spread(mean_rel).mean;
    p.max_rel = mean_spread(max_rel).mean;
    // The truth's own error bounds what can be measured; a point equal to the truth (its own
    // settings) measures nothing.
    p.truth_limited = p.rmse == 0.0 ||
                      (std::isfinite(truth.rmse) && p.rmse <= k_truth_limited_factor * truth.rmse);
}

/// "knob=value" strings as a JSON object, numbers as numbers.
json settings_json(const std::vector<std::string>& kvs) {
    json settings = json::object();
    for (const auto& kv : kvs) {
        const auto v = parse_number(value_of(kv));
        settings[knob_of(kv)] = v ? json(*v) : json(value_of(kv));
    }
    return settings;
}

std::string settings_text(const std::vector<std::string>& s) {
    return fmt::format("{}", fmt::join(s, " "));
}

} // namespace

bool numeric_axis(const Method& m, const std::string& knob,
                  const std::vector<std::string>& values) {
    const auto knobs = m.knobs();
    const Knob* k = find_knob(knobs, knob);
    const bool numbers = std::all_of(values.begin(), values.end(), [](const std::string& v) {
        return parse_number(v).has_value();
    });
    if (!k || k->type == KnobType::text) return numbers; // legacy: undeclared type
    return k->numeric() && numbers;                      // a word ("all") is no point on an axis
}

std::vector<StudyFit> fit_study(const StudyOutcome& o) {
    std::vector<StudyFit> fits;
    for (size_t a = 0; a < o.axes.size(); ++a) {
        if (!o.numeric[a]) {
            StudyFit f;
            f.axis = o.axes[a];
            f.against = o.axes[a];
            f.fit.reason =
                "categorical: a choice or on/off knob (or a word among the values), so the "
                "points are grouped by value and never fitted";
            fits.push_back(f);
            continue;
        }
        // Groups: the points that share every other axis's setting, in sweep order.
        std::vector<std::vector<std::string>> keys;
        std::vector<std::vector<const StudyPoint*>> groups;
        for (const auto& p : o.points) {
            std::vector<std::string> key;
            for (size_t b = 0; b < p.settings.size(); ++b)
                if (b != a) key.push_back(p.settings[b]);
            auto it = std::find(keys.begin(), keys.end(), key);
            if (it == keys.end()) {
                keys.push_back(key);
                groups.emplace_back();
                it = keys.end() - 1;
            }
            groups[size_t(it - keys.begin())].push_back(&p);
        }
        for (size_t g = 0; g < groups.size(); ++g) {
            StudyFit by_knob{o.axes[a], o.axes[a], keys[g], {}};
            StudyFit by_time{o.axes[a], "time", keys[g], {}};
            std::vector<CurvePoint> vk, vt;
            std::vector<double> times;
            for (const StudyPoint* p : groups[g]) {
                const double x = parse_number(value_of(p->settings[a])).value_or(NAN);
                vk.push_back({x, p->rmse, p->spread, p->truth_limited});
                vt.push_back({p->seconds.median, p->rmse, p->spread, p->truth_limited});
                if (p->error.empty()) times.push_back(p->seconds.median);
            }
            by_knob.fit = fit_order(vk);
            std::vector<double> reversed(times.rbegin(), times.rend());
            if (increasing(times) || increasing(reversed)) {
                by_time.fit = fit_order(vt);
            } else {
                by_time.fit.reason = fmt::format(
                    "time is not monotone along {} (median seconds {:.3g}): timer noise "
                    "or fixed costs dominate, so no order against time",
                    o.axes[a], fmt::join(times, ", "));
            }
            fits.push_back(std::move(by_knob));
            fits.push_back(std::move(by_time));
        }
    }
    return fits;
}

const StudyFit* find_fit(const StudyOutcome& o, const std::string& axis,
                         const std::string& against) {
    const std::string want = against == "knob" ? axis : against;
    for (const auto& f : o.fits)
        if (f.axis == axis && f.against == want) return &f;
    return nullptr;
}

Expected<StudyOutcome> measure_study(const Registry& registry, const Scene& scene,
                                     const StudyRequest& o, const Reference* plan_truth,
                                     std::shared_ptr<const StudyTruth>* figure_truth) {
    Expected<std::unique_ptr<Subject>> made = make_subject(registry, scene, o);
    if (!made) return made.error();
    const Subject& subject = **made;
    Expected<Sweep> sweep = expand_sweeps(o.sweeps);
    if (!sweep) return sweep.error();
    // Validate every point's knobs before rendering anything.
    for (const auto& c : sweep->combos) {
        std::vector<std::string> all = o.sets;
        all.insert(all.end(), c.begin(), c.end());
        if (Status s = subject.check(all); !s) return s.error();
    }
    StudyOutcome out;
    out.axes = sweep->axes;
    const Method* method = subject.method();
    for (size_t a = 0; a < sweep->axes.size(); ++a)
        out.numeric.push_back(
            method ? numeric_axis(*method, sweep->axes[a], sweep->values[a])
                   : std::all_of(sweep->values[a].begin(), sweep->values[a].end(),
                                 [](const std::string& v) { return parse_number(v).has_value(); }));
    const bool seeded = subject.takes_seeds() && !names_knob(o.sets, "seed") &&
                        std::find(out.axes.begin(), out.axes.end(), "seed") == out.axes.end();
    out.repeat = o.repeat > 0 ? o.repeat : k_default_study_repeat;
    out.seeds = !seeded ? 1 : (o.seeds > 0 ? o.seeds : k_default_study_seeds);

    std::shared_ptr<const StudyTruth> truth = figure_truth ? *figure_truth : nullptr;
    if (!truth) {
        auto t = study_truth(registry, scene, subject, o, *sweep, plan_truth);
        if (!t) return t.error();
        if (*t) truth = std::make_shared<const StudyTruth>(std::move(**t));
    }

    std::vector<std::vector<Image>> images;
    for (const auto& c : sweep->combos) {
        std::vector<std::string> all = o.sets;
        all.insert(all.end(), c.begin(), c.end());
        StudyPoint p;
        p.settings = c;
        images.push_back(render_point(subject, all, out.seeds, out.repeat, p));
        std::fprintf(stderr, "  %s: %.3f s median of %zu run(s)%s\n", settings_text(c).c_str(),
                     p.seconds.median, p.runs.size(), p.error.empty() ? "" : " (failed)");
        out.points.push_back(std::move(p));
    }
    out.clock = subject.clock();
    if (!truth)
        if (const auto i = most_accurate_point(method ? method->knobs() : std::vector<Knob>{},
                                               *sweep, images)) {
            StudyTruth t;
            t.image = images[*i].front();
            t.name = fmt::format(
                "{} at {} (no truth oracle runs on this scene; the most accurate sweep point "
                "stands in, so its own error reads 0)",
                o.method, settings_text(out.points[*i].settings));
            t.how = "not known: the truth is the study's own most accurate point";
            truth = std::make_shared<const StudyTruth>(std::move(t));
        }
    if (truth) {
        out.truth = truth->name;
        out.truth_rmse = truth->rmse;
        out.truth_rmse_how = truth->how;
        for (size_t i = 0; i < out.points.size(); ++i)
            if (!images[i].empty()) measure_point(out.points[i], images[i], *truth);
        if (figure_truth && !*figure_truth) *figure_truth = truth;
    }
    out.fits = fit_study(out);
    return out;
}

json study_json(const StudyOutcome& o) {
    json j;
    j["truth"] = o.truth;
    j["truth_rmse"] = json_number(o.truth_rmse);
    j["truth_rmse_how"] = o.truth_rmse_how;
    j["repeat"] = o.repeat;
    j["seeds"] = o.seeds;
    j["clock"] = o.clock;
    j["axes"] = json::array();
    for (size_t a = 0; a < o.axes.size(); ++a)
        j["axes"].push_back(
            {{"name", o.axes[a]}, {"type", o.numeric[a] ? "numeric" : "categorical"}});
    j["points"] = json::array();
    j["rows"] = json::array();
    for (size_t i = 0; i < o.points.size(); ++i) {
        const StudyPoint& p = o.points[i];
        const json settings = settings_json(p.settings);
        json runs = json::array();
        for (double t : p.seconds.runs)
            runs.push_back(json_number(t));
        j["points"].push_back({{"settings", settings},
                               {"seconds",
                                {{"median", json_number(p.seconds.median)},
                                 {"min", json_number(p.seconds.min)},
                                 {"max", json_number(p.seconds.max)},
                                 {"runs", runs}}},
                               {"cpu_seconds", json_number(p.cpu_seconds)},
                               {"rmse", json_number(p.rmse)},
                               {"mean_rel", json_number(p.mean_rel)},
                               {"max_rel", json_number(p.max_rel)},
                               {"spread", json_number(p.spread)},
                               {"truth_limited", p.truth_limited},
                               {"error", p.error},
                               {"note", p.note}});
        for (const StudyRun& r : p.runs)
            j["rows"].push_back({{"point", i},
                                 {"settings", settings},
                                 {"seed", r.seed},
                                 {"repeat", r.repeat},
                                 {"wall_seconds", json_number(r.wall_seconds)},
                                 {"cpu_seconds", json_number(r.cpu_seconds)},
                                 {"rmse", json_number(r.rmse)},
                                 {"mean_rel", json_number(r.mean_rel)},
                                 {"max_rel", json_number(r.max_rel)}});
    }
    j["fits"] = json::array();
    for (const StudyFit& f : o.fits) {
        json jf{{"axis", f.axis},
                {"against", f.against == "time" ? "time" : f.against},
                {"group", f.group},
                {"points", f.fit.points}};
        if (f.fit.fitted()) {
            jf["order"] = f.fit.order;
            jf["interval"] = {json_number(f.fit.lo), json_number(f.fit.hi)};
        } else {
            jf["reason"] = f.fit.reason;
        }
        j["fits"].push_back(jf);
    }
    return j;
}

std::string study_csv(const StudyOutcome& o) {
    auto quoted = [](std::string s) {
        std::string q = "\"";
        for (char c : s)
            q += c == '"' ? std::string("\"\"") : std::string(1, c);
        return q + "\"";
    };
    std::string csv =
        "point,settings,seed,repeat,wall_seconds,cpu_seconds,rmse,mean_rel,max_rel,truth_limited\n";
    for (size_t i = 0; i < o.points.size(); ++i) {
        const StudyPoint& p = o.points[i];
        for (const StudyRun& r : p.runs)
            csv +=
                fmt::format("{},{},{},{},{},{},{},{},{},{}\n", i, quoted(settings_text(p.settings)),
                            r.seed, r.repeat, r.wall_seconds, r.cpu_seconds, r.rmse, r.mean_rel,
                            r.max_rel, p.truth_limited ? 1 : 0);
        if (p.runs.empty())
            csv += fmt::format("{},{},,,,,,,,{}\n", i, quoted(settings_text(p.settings)),
                               p.truth_limited ? 1 : 0);
    }
    return csv;
}

namespace {

std::string fmt_or(double v, const char* none = "&ndash;") {
    return std::isfinite(v) ? fmt::format("{:.4g}", v) : std::string(none);
}

/// The log-log frame over the points (x, RMSE) with both positive, reaching down to the
/// truth's own RMSE when known; none when no point has both.
std::optional<LogFrame> log_frame(const std::vector<std::pair<double, double>>& xy,
                                  double truth_rmse) {
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const auto& [x, rmse] : xy)
        if (x > 0 && rmse > 0) {
            x0 = std::min(x0, std::log10(x));
            x1 = std::max(x1, std::log10(x));
            y0 = std::min(y0, std::log10(rmse));
            y1 = std::max(y1, std::log10(rmse));
        }
    if (!std::isfinite(x0)) return std::nullopt;
    if (truth_rmse > 0) y0 = std::min(y0, std::log10(truth_rmse));
    return LogFrame(x0, x1, y0, y1);
}

/// The truth's own RMSE as a dashed line across the frame (nothing when it is not known).
std::string truth_line(const LogFrame& frame, double truth_rmse) {
    if (!(truth_rmse > 0)) return "";
    return fmt::format("<line x1={0} x2={1} y1={2} y2={2} stroke='#888' stroke-dasharray='4 "
                       "3'><title>the truth's "
                       "own RMSE {3:.3g}</title></line>",
                       LogFrame::L, LogFrame::W - 10, frame.py(std::log10(truth_rmse)), truth_rmse);
}

/// A point's marker, hollow when truth-limited; `title` is its (escaped) tooltip.
std::string marker(double X, double Y, const char* colour, bool hollow, const std::string& title) {
    return fmt::format(
        "<circle cx={:.1f} cy={:.1f} r=4 fill='{}' stroke='{}'><title>{}</title></circle>", X, Y,
        hollow ? "#fff" : colour, colour, title);
}

/// Appends the pixel (X, Y) to an SVG path: a move for the first, a line after.
void extend_path(std::string& path, double X, double Y) {
    path += fmt::format("{}{:.1f},{:.1f} ", path.empty() ? "M" : "L", X, Y);
}

std::string legend_entry(const char* colour, const std::string& label) {
    return fmt::format("<span style='color:{}'>&#9679; {}</span> ", colour, xml_escape(label));
}

/// The errors to read a time off at: 1, 2 and 5 times each power of ten within [lo, hi].
std::vector<double> rmse_targets(double lo, double hi) {
    std::vector<double> targets;
    if (std::isfinite(lo))
        for (double d = std::floor(std::log10(lo)); d <= std::ceil(std::log10(hi)); d += 1)
            for (double m : {1.0, 2.0, 5.0})
                if (const double t = m * std::pow(10.0, d); t >= lo && t <= hi)
                    targets.push_back(t);
    return targets;
}

/// One plot of a study: RMSE against time or against one numeric knob. Points form series
/// along one axis (the plotted knob, or on the time plot the first numeric knob); each series
/// is one setting of the other axes, as the fits are grouped.
struct StudyPlot {
    const StudyOutcome& o;
    bool by_time;
    size_t axis, series_axis; ///< o.axes.size(): none

    StudyPlot(const StudyOutcome& outcome, const std::string& against)
        : o(outcome), by_time(against == "time") {
        const size_t none = o.axes.size();
        axis = by_time ? none
                       : size_t(std::find(o.axes.begin(), o.axes.end(), against) - o.axes.begin());
        series_axis = axis;
        if (by_time)
            for (size_t a = 0; a < o.axes.size() && series_axis == none; ++a)
                if (o.numeric[a]) series_axis = a;
    }
    double x(const StudyPoint& p) const {
        return by_time ? p.seconds.median : parse_number(value_of(p.settings[axis])).value_or(NAN);
    }
    std::string series(const StudyPoint& p) const {
        std::vector<std::string> key;
        for (size_t b = 0; b < p.settings.size(); ++b)
            if (b != series_axis) key.push_back(p.settings[b]);
        return settings_text(key);
    }
    /// The fit drawn with series `label` (of its axis against this plot's x), or null.
    const StudyFit* fit_of(const std::string& label) const {
        for (const auto& f : o.fits)
            if (series_axis != o.axes.size() && f.axis == o.axes[series_axis] &&
                f.against == (by_time ? std::string("time") : o.axes[axis]) &&
                settings_text(f.group) == label && f.fit.fitted())
                return &f;
        return nullptr;
    }
};

/// The markers and the joining path of one series of a study plot.
std::string series_svg(const StudyPlot& plot, const LogFrame& frame, const std::string& label,
                       const char* colour) {
    std::string s, path;
    for (const auto& p : plot.o.points) {
        if (plot.series(p) != label || !(plot.x(p) > 0) || !(p.rmse > 0)) continue;
        const double X = frame.px(std::log10(plot.x(p))), Y = frame.py(std::log10(p.rmse));
        extend_path(path, X, Y);
        s += marker(X, Y, colour, p.truth_limited,
                    fmt::format("{}: {:.3g} s, RMSE {:.3g}{}",
                                xml_escape(settings_text(p.settings)), p.seconds.median, p.rmse,
                                p.truth_limited ? " (truth-limited, not fitted)" : ""));
    }
    return s + fmt::format("<path d='{}' fill=none stroke='{}' stroke-opacity=0.3/>", path, colour);
}

/// A series' fitted line over its fitted points' range, and its 95% interval as a fan about
/// the range's centre; nothing when the series has no fit.
std::string fit_svg(const StudyPlot& plot, const LogFrame& frame, const std::string& label,
                    const char* colour) {
    const StudyFit* f = plot.fit_of(label);
    if (!f) return "";
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& p : plot.o.points)
        if (plot.series(p) == label && plot.x(p) > 0 && !p.truth_limited) {
            lo = std::min(lo, std::log(plot.x(p)));
            hi = std::max(hi, std::log(plot.x(p)));
        }
    const double mid = 0.5 * (lo + hi), ymid = f->fit.log_c + f->fit.order * mid;
    std::string s;
    for (const auto& [slope, dash] :
         {std::pair{f->fit.order, "0"}, std::pair{f->fit.lo, "2 3"}, std::pair{f->fit.hi, "2 3"}}) {
        const double ya = ymid + slope * (lo - mid), yb = ymid + slope * (hi - mid);
        s +=
            fmt::format("<line x1={:.1f} y1={:.1f} x2={:.1f} y2={:.1f} stroke='{}' "
                        "stroke-dasharray='{}'/>",
                        frame.px(lo / std::log(10.0)), frame.py(ya / std::log(10.0)),
                        frame.px(hi / std::log(10.0)), frame.py(yb / std::log(10.0)), colour, dash);
    }
    return s;
}

/// Log-log SVG of RMSE against `against` ("time" or a numeric axis): one series per group of
/// the other axes' settings, hollow markers for truth-limited points, the fitted line of each
/// group with its 95% interval as a fan about the data's centre, and the truth's own error as
/// a dashed line.
std::string study_svg(const StudyOutcome& o, const std::string& against) {
    const StudyPlot plot(o, against);
    std::vector<std::pair<double, double>> xy;
    for (const auto& p : o.points)
        xy.emplace_back(plot.x(p), p.rmse);
    const std::optional<LogFrame> frame = log_frame(xy, o.truth_rmse);
    if (!frame)
        return "<p>No point has a positive value and error on this axis: nothing to plot.</p>";
    std::string s = frame->open(plot.by_time ? std::string("wall time (s), median") : against);
    s += truth_line(*frame, o.truth_rmse);
    std::vector<std::string> labels;
    for (const auto& p : o.points)
        if (std::find(labels.begin(), labels.end(), plot.series(p)) == labels.end())
            labels.push_back(plot.series(p));
    std::string legend;
    for (size_t g = 0; g < labels.size(); ++g) {
        const char* colour = plot_colours[g % std::size(plot_colours)];
        s += series_svg(plot, *frame, labels[g], colour) + fit_svg(plot, *frame, labels[g], colour);
        legend += legend_entry(colour, labels[g].empty() ? std::string("all points") : labels[g]);
    }
    return s + "</svg><div style='font-size:12px'>" + legend +
           "&#9675; truth-limited (not fitted); dashed: the fit's 95% interval</div>";
}

} // namespace

std::string study_html(const StudyOutcome& o) {
    std::string h = fmt::format(
        "<p>error against: {}; the truth's own RMSE: {} ({}). {} timed run(s) per point and "
        "seed, {} seed(s); time is the {}.</p>",
        xml_escape(o.truth), fmt_or(o.truth_rmse, "unknown"), xml_escape(o.truth_rmse_how),
        o.repeat, o.seeds, xml_escape(o.clock));
    h += "<div style='display:flex;flex-wrap:wrap;gap:1em'>";
    h += "<figure>" + study_svg(o, "time") + "<figcaption>RMSE against time</figcaption></figure>";
    for (size_t a = 0; a < o.axes.size(); ++a)
        if (o.numeric[a])
            h += "<figure>" + study_svg(o, o.axes[a]) +
                 fmt::format("<figcaption>RMSE against {}</figcaption></figure>",
                             xml_escape(o.axes[a]));
    h += "</div>";
    h += "<table><tr><th>axis</th><th>against</th><th>group</th><th>order</th><th>95% "
         "interval</th><th>points</th>"
         "<th>why not fitted</th></tr>";
    for (const auto& f : o.fits)
        h += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=num>{}</td><td class=num>{}</td>"
            "<td class=num>{}</td><td>{}</td></tr>",
            xml_escape(f.axis), xml_escape(f.against), xml_escape(settings_text(f.group)),
            fmt_or(f.fit.order),
            f.fit.fitted() ? fmt::format("[{:.4g}, {:.4g}]", f.fit.lo, f.fit.hi)
                           : std::string("&ndash;"),
            f.fit.points, xml_escape(f.fit.reason));
    h += "</table>";
    // Time to reach an error: read off each fit against time, at the errors the study spans.
    double lo = INFINITY, hi = 0;
    for (const auto& p : o.points)
        if (p.rmse > 0 && !p.truth_limited) {
            lo = std::min(lo, p.rmse);
            hi = std::max(hi, p.rmse);
        }
    const std::vector<double> targets = rmse_targets(lo, hi);
    bool any_time_fit = false;
    for (const auto& f : o.fits)
        any_time_fit |= f.against == "time" && f.fit.fitted();
    if (!targets.empty() && any_time_fit) {
        h += "<table><caption>time to reach an RMSE (seconds, on the fitted "
             "line)</caption><tr><th>fit</th>";
        for (double t : targets)
            h += fmt::format("<th>{:.3g}</th>", t);
        h += "</tr>";
        for (const auto& f : o.fits) {
            if (f.against != "time" || !f.fit.fitted()) continue;
            h += fmt::format("<tr><td>{} {}</td>", xml_escape(f.axis),
                             xml_escape(settings_text(f.group)));
            for (double t : targets)
                h += fmt::format("<td class=num>{}</td>", fmt_or(time_to_error(f.fit, t)));
            h += "</tr>";
        }
        h += "</table>";
    }
    h += "<table><tr><th>settings</th><th>time (s) median [min, "
         "max]</th><th>RMSE</th><th>spread</th>"
         "<th>mean rel</th><th>max rel</th><th>note</th></tr>";
    for (const auto& p : o.points)
        h += fmt::format("<tr><td>{}</td><td class=num>{} [{}, {}]</td><td class=num>{}</td><td "
                         "class=num>{}</td>"
                         "<td class=num>{}</td><td class=num>{}</td><td>{}</td></tr>",
                         xml_escape(settings_text(p.settings)), fmt_or(p.seconds.median),
                         fmt_or(p.seconds.min), fmt_or(p.seconds.max), fmt_or(p.rmse),
                         fmt_or(p.spread), fmt_or(p.mean_rel), fmt_or(p.max_rel),
                         (p.truth_limited ? std::string("truth-limited; ") : std::string()) +
                             xml_escape(p.note) +
                             (p.error.empty() ? "" : "<pre>" + xml_escape(p.error) + "</pre>"));
    return h + "</table>";
}

namespace {

bool on_front_candidate(const StudyPoint& p) {
    return p.error.empty() && !p.truth_limited && std::isfinite(p.rmse) && p.rmse > 0 &&
           std::isfinite(p.seconds.median) && p.seconds.median > 0;
}

/// The member's fit against time that reaches `target` soonest (over its groups), or null.
const StudyFit* fastest_time_fit(const StudyOutcome& o, double target, double& seconds) {
    const StudyFit* best = nullptr;
    seconds = NAN;
    for (const auto& f : o.fits) {
        if (f.against != "time" || !f.fit.fitted()) continue;
        const double t = time_to_error(f.fit, target);
        if (std::isfinite(t) && (!best || t < seconds)) {
            best = &f;
            seconds = t;
        }
    }
    return best;
}

/// The fastest measured point at or below `target` (truth-limited points excluded): NaN if none.
double measured_time_to_error(const StudyOutcome& o, double target) {
    double best = NAN;
    for (const auto& p : o.points)
        if (on_front_candidate(p) && p.rmse <= target && !(p.seconds.median >= best))
            best = p.seconds.median;
    return best;
}

} // namespace

std::vector<ParetoPoint> pareto_front(const std::vector<FigureMember>& members) {
    std::vector<ParetoPoint> all;
    for (size_t m = 0; m < members.size(); ++m)
        for (size_t i = 0; i < members[m].outcome->points.size(); ++i)
            if (on_front_candidate(members[m].outcome->points[i])) all.push_back({m, i});
    auto at = [&](const ParetoPoint& q) -> const StudyPoint& {
        return members[q.member].outcome->points[q.point];
    };
    std::sort(all.begin(), all.end(), [&](const ParetoPoint& a, const ParetoPoint& b) {
        const StudyPoint &pa = at(a), &pb = at(b);
        return pa.seconds.median != pb.seconds.median ? pa.seconds.median < pb.seconds.median
                                                      : pa.rmse < pb.rmse;
    });
    // Sweeping by time, a point is on the front when it beats the best error of every faster one.
    std::vector<ParetoPoint> front;
    double best = INFINITY;
    for (const auto& q : all)
        if (at(q).rmse < best) {
            front.push_back(q);
            best = at(q).rmse;
        }
    return front;
}

namespace {

/// Whether point i of member m is on the front.
bool on_front(const std::vector<ParetoPoint>& front, size_t m, size_t i) {
    return std::any_of(front.begin(), front.end(),
                       [&](const ParetoPoint& q) { return q.member == m && q.point == i; });
}

/// The figure's opening: its truth and what each member's time measures.
std::string figure_intro(const std::string& name, const std::vector<FigureMember>& members) {
    const StudyOutcome& first = *members.front().outcome;
    std::string h = fmt::format(
        "<section class=figure><h3>figure: {}</h3><p>every study of this figure against one "
        "truth: {}; its own RMSE: {} ({}). Time per member: ",
        xml_escape(name), xml_escape(first.truth), fmt_or(first.truth_rmse, "unknown"),
        xml_escape(first.truth_rmse_how));
    for (size_t m = 0; m < members.size(); ++m)
        h += fmt::format("{}{}: the {}", m ? "; " : "", xml_escape(members[m].label),
                         xml_escape(members[m].outcome->clock));
    return h + ".</p>";
}

/// The plot of every member's RMSE against time, with the Pareto front; empty when no point
/// was measured.
std::string figure_plot(const std::vector<FigureMember>& members,
                        const std::vector<ParetoPoint>& front) {
    const double truth_rmse = members.front().outcome->truth_rmse;
    std::vector<std::pair<double, double>> xy;
    for (const auto& mem : members)
        for (const auto& p : mem.outcome->points)
            xy.emplace_back(p.seconds.median, p.rmse);
    const std::optional<LogFrame> frame = log_frame(xy, truth_rmse);
    if (!frame) return "";
    std::string svg = frame->open("time (s), median") + truth_line(*frame, truth_rmse);
    std::string legend;
    for (size_t m = 0; m < members.size(); ++m) {
        const char* colour = plot_colours[m % std::size(plot_colours)];
        std::string path;
        for (const auto& p : members[m].outcome->points) {
            if (!(p.seconds.median > 0) || !(p.rmse > 0)) continue;
            const double X = frame->px(std::log10(p.seconds.median)),
                         Y = frame->py(std::log10(p.rmse));
            extend_path(path, X, Y);
            svg +=
                marker(X, Y, colour, p.truth_limited,
                       fmt::format("{} {}: {:.3g} s, RMSE {:.3g}{}", xml_escape(members[m].label),
                                   xml_escape(settings_text(p.settings)), p.seconds.median, p.rmse,
                                   p.truth_limited ? " (truth-limited)" : ""));
        }
        svg += fmt::format("<path d='{}' fill=none stroke='{}' stroke-opacity=0.4/>", path, colour);
        legend += legend_entry(colour, members[m].label);
    }
    std::string front_path;
    for (const auto& q : front) {
        const StudyPoint& p = members[q.member].outcome->points[q.point];
        extend_path(front_path, frame->px(std::log10(p.seconds.median)),
                    frame->py(std::log10(p.rmse)));
    }
    svg += fmt::format(
        "<path d='{}' fill=none stroke='#000' stroke-width=1.5 stroke-dasharray='6 3'/></svg>",
        front_path);
    return "<figure>" + svg + "<figcaption style='font-size:12px'>RMSE against time. " + legend +
           "&#9675; truth-limited; black dashes: the Pareto front (no point of any member is both "
           "faster and more "
           "accurate)</figcaption></figure>";
}

/// Each member's order of RMSE against time, with its interval or why it was not fitted.
std::string figure_order_table(const std::vector<FigureMember>& members) {
    std::string h = "<table><caption>order of RMSE against time (95% "
                    "interval)</caption><tr><th>member</th><th>axis</th>"
                    "<th>group</th><th>order</th><th>95% interval</th><th>why not fitted</th></tr>";
    for (const auto& mem : members)
        for (const auto& f : mem.outcome->fits)
            if (f.against == "time")
                h +=
                    fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td class=num>{}</td><td "
                                "class=num>{}</td>"
                                "<td>{}</td></tr>",
                                xml_escape(mem.label), xml_escape(f.axis),
                                xml_escape(settings_text(f.group)), fmt_or(f.fit.order),
                                f.fit.fitted() ? fmt::format("[{:.3g}, {:.3g}]", f.fit.lo, f.fit.hi)
                                               : std::string("&ndash;"),
                                xml_escape(f.fit.reason));
    return h + "</table>";
}

/// Time to reach an RMSE: on the fitted line (the fastest group) and the fastest point
/// measured at or below it; the targets span the errors the figure measured.
std::string figure_time_table(const std::vector<FigureMember>& members) {
    double lo = INFINITY, hi = 0;
    for (const auto& mem : members)
        for (const auto& p : mem.outcome->points)
            if (on_front_candidate(p)) {
                lo = std::min(lo, p.rmse);
                hi = std::max(hi, p.rmse);
            }
    const std::vector<double> targets = rmse_targets(lo, hi);
    if (targets.empty()) return "";
    std::string h = "<table><caption>seconds to reach an RMSE: fitted line / fastest measured "
                    "point (&ndash;: not "
                    "reached)</caption><tr><th>member</th>";
    for (double t : targets)
        h += fmt::format("<th>{:.3g}</th>", t);
    h += "</tr>";
    for (const auto& mem : members) {
        h += fmt::format("<tr><td>{}</td>", xml_escape(mem.label));
        for (double t : targets) {
            double fitted = NAN;
            fastest_time_fit(*mem.outcome, t, fitted);
            h += fmt::format("<td class=num>{} / {}</td>", fmt_or(fitted),
                             fmt_or(measured_time_to_error(*mem.outcome, t)));
        }
        h += "</tr>";
    }
    return h + "</table>";
}

/// Every point of every member, marked when it is on the Pareto front.
std::string figure_point_table(const std::vector<FigureMember>& members,
                               const std::vector<ParetoPoint>& front) {
    std::string h = "<table><caption>every "
                    "point</caption><tr><th>member</th><th>settings</th><th>RMSE</th><th>seconds "
                    "median [min, max]</th><th>Pareto</th><th>note</th></tr>";
    for (size_t m = 0; m < members.size(); ++m)
        for (size_t i = 0; i < members[m].outcome->points.size(); ++i) {
            const StudyPoint& p = members[m].outcome->points[i];
            h += fmt::format("<tr><td>{}</td><td>{}</td><td class=num>{}</td><td class=num>{} [{}, "
                             "{}]</td><td>{}</td>"
                             "<td>{}</td></tr>",
                             xml_escape(members[m].label), xml_escape(settings_text(p.settings)),
                             fmt_or(p.rmse), fmt_or(p.seconds.median), fmt_or(p.seconds.min),
                             fmt_or(p.seconds.max), on_front(front, m, i) ? "&#10003;" : "",
                             p.truth_limited    ? "truth-limited"
                             : !p.error.empty() ? "failed"
                                                : "");
        }
    return h + "</table>";
}

} // namespace

std::string figure_html(const std::string& name, const std::vector<FigureMember>& members) {
    if (members.empty()) return {};
    const std::vector<ParetoPoint> front = pareto_front(members);
    const std::string intro = figure_intro(name, members), plot = figure_plot(members, front);
    if (plot.empty()) return intro + "<p>No point was measured: nothing to plot.</p></section>";
    return intro + plot + figure_order_table(members) + figure_time_table(members) +
           figure_point_table(members, front) + "</section>";
}

std::vector<std::pair<std::string, std::vector<FigureMember>>>
scene_figures(const SceneRecord& scene) {
    std::vector<std::pair<std::string, std::vector<FigureMember>>> figures;
    for (const auto& st : scene.studies) {
        if (st.figure.empty() || !st.error.empty()) continue;
        auto it = std::find_if(figures.begin(), figures.end(),
                               [&](const auto& f) { return f.first == st.figure; });
        if (it == figures.end()) it = figures.insert(figures.end(), {st.figure, {}});
        const std::string label =
            st.set.empty() ? st.method : fmt::format("{} {}", st.method, fmt::join(st.set, " "));
        it->second.push_back({label, &st.outcome});
    }
    return figures;
}

json figure_json(const std::string& name, const std::vector<FigureMember>& members) {
    json j{{"name", name}, {"members", json::array()}, {"pareto", json::array()}};
    for (const auto& m : members)
        j["members"].push_back(m.label);
    if (!members.empty()) {
        j["truth"] = members.front().outcome->truth;
        j["truth_rmse"] = json_number(members.front().outcome->truth_rmse);
    }
    for (const auto& q : pareto_front(members)) {
        const StudyPoint& p = members[q.member].outcome->points[q.point];
        const json settings = settings_json(p.settings);
        j["pareto"].push_back({{"member", q.member},
                               {"point", q.point},
                               {"label", members[q.member].label},
                               {"settings", settings},
                               {"seconds", json_number(p.seconds.median)},
                               {"rmse", json_number(p.rmse)}});
    }
    return j;
}

int run_study(const Registry& registry, const StudyOptions& o) {
    Expected<Scene> scene = load_scene(o.scene);
    if (!scene) return fail_with(scene.error());
    // The study folder is crosslight's, replaced whole: checked before anything is measured.
    if (Status s = check_output_folder(o.out, {o.scene}, "--out"); !s) return fail_with(s.error());
    Expected<StudyOutcome> outcome =
        measure_study(registry, *scene,
                      StudyRequest{o.method, o.is_oracle, o.quality, o.sweeps, o.sets, o.truth_sets,
                                   o.repeat, o.seeds});
    if (!outcome) return fail_with(outcome.error());
    json j = study_json(*outcome);
    j["scene"] = scene->name;
    j["method"] = o.method;
    j["command"] = o.command_line;
    const std::string html = fmt::format(
        "<!doctype html><html><head><meta charset=utf-8><title>crosslight study</title><style>"
        "body{{font:14px system-ui,sans-serif;margin:1.5em}} "
        "table{{border-collapse:collapse;margin:1em 0}} "
        "td,th{{border:1px solid #ccc;padding:3px 6px}} "
        ".num{{text-align:right;font-variant-numeric:tabular-nums}}"
        "</style></head><body><h1>{} on {}</h1>{}<p><code>{}</code></p></body></html>\n",
        xml_escape(o.method), xml_escape(scene->name), study_html(*outcome),
        xml_escape(o.command_line));

    // Outputs, into a staging folder renamed into place when complete.
    auto staging = StagedFolder::create(o.out);
    if (!staging) return fail_with(staging.error());
    const std::string json_text = j.dump(2, ' ', false, json::error_handler_t::replace);
    const fs::path dir = (*staging)->path();
    Status st = write_text_atomic(dir / "study.json", json_text + "\n");
    if (st) st = write_text_atomic(dir / "study.csv", study_csv(*outcome));
    if (st) st = write_text_atomic(dir / "index.html", html);
    if (st) st = (*staging)->commit();
    if (!st) return fail_with(st.error());
    print_error(fmt::format("study: {} point(s); {}\n", outcome->points.size(),
                            (fs::absolute(o.out) / "index.html").string()));
    for (const auto& f : outcome->fits)
        print_error(fmt::format("  {} vs {}{}: {}\n", f.axis, f.against,
                                f.group.empty() ? "" : " [" + settings_text(f.group) + "]",
                                f.fit.fitted()
                                    ? fmt::format("order {:.3f} [{:.3f}, {:.3f}] over {} points",
                                                  f.fit.order, f.fit.lo, f.fit.hi, f.fit.points)
                                    : f.fit.reason));
    if (o.json) std::printf("%s\n", json_text.c_str());
    for (const auto& p : outcome->points)
        if (!p.error.empty()) return 3;
    return 0;
}

} // namespace cl
