// Every method × every calibration scene (in the style of pbrt-v4's integrators_test.cpp):
// where the plan says a method runs a scenes/calibration file, its image must match the
// analytic oracle's closed form under the tolerance the report applies to that pair (the
// scene's [check.tolerance."METHOD:analytic"], else the suite's written default), judged by
// the suite's own code (tolerance_for, compare_images, apply_tolerance). One test per pair, so
// a failure names the method and the scene.
//
// Cost: the calibration scenes are 64 x 64 or smaller at samples = 1, rendered with their own
// [check.settings] (the heaviest, area-light's 1024 light samples and pathtrace's 256 spp, are
// what validate already runs in CI); the whole matrix adds about the seconds measured in the
// commit that added it.

#include "core/scene/loader.h"
#include "core/scene/planner.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/registry.h"
#include "reports/suite/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace cl {
namespace {

namespace fs = std::filesystem;

struct MethodScene {
    std::string method;
    fs::path file;
    std::string load_error; ///< the scene did not load or plan: the pair fails with this
};

const Registry& registry() {
    static const Registry r = make_registry();
    return r;
}

std::vector<fs::path> calibration_files() {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(fs::path(CL_SOURCE_DIR) / "scenes" / "calibration"))
        if (e.path().extension() == ".toml") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

/// The (method, calibration file) pairs the planner runs, in file then registry order.
std::vector<MethodScene> planned_pairs() {
    std::vector<MethodScene> pairs;
    for (const fs::path& f : calibration_files()) {
        const Expected<Scene> scene = load_scene(f);
        if (!scene) {
            pairs.push_back({"load", f, scene.error().format()});
            continue;
        }
        const Expected<Plan> plan =
            make_plan(*scene, registry().method_list(), registry().candidates(*scene));
        if (!plan) {
            pairs.push_back({"plan", f, plan.error().format()});
            continue;
        }
        for (const PlannedMethod& pm : plan->methods)
            if (pm.runs) pairs.push_back({pm.name, f, ""});
    }
    return pairs;
}

std::string pair_name(const ::testing::TestParamInfo<MethodScene>& info) {
    std::string name = info.param.method + "_" + info.param.file.stem().string();
    std::replace_if(
        name.begin(), name.end(),
        [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
    return name;
}

class MethodOnCalibrationScene : public ::testing::TestWithParam<MethodScene> {};

TEST_P(MethodOnCalibrationScene, MatchesItsClosedForm) {
    const MethodScene& p = GetParam();
    ASSERT_TRUE(p.load_error.empty()) << p.load_error;
    const Expected<Scene> scene = load_scene(p.file);
    ASSERT_TRUE(scene.has_value()) << scene.error().format();
    const Method* method = registry().method(p.method);
    const Oracle* analytic = registry().oracle("analytic");
    ASSERT_NE(method, nullptr);
    ASSERT_NE(analytic, nullptr);
    ASSERT_TRUE(analytic->unsupported(*scene).empty()) << "calibration scenes have closed forms";

    const Expected<Options> options = method_options(*scene, *method, {});
    ASSERT_TRUE(options.has_value()) << options.error().format();
    const Expected<RenderResult> ours = method->render(*scene, *options);
    ASSERT_TRUE(ours.has_value()) << ours.error().format();
    const Expected<Reference> truth = analytic->render(*scene, Quality::ci, {});
    ASSERT_TRUE(truth.has_value()) << truth.error().format();

    const std::optional<ToleranceSpec> tol = tolerance_for(*scene, p.method, "analytic");
    ASSERT_TRUE(tol.has_value()) << "no tolerance for " << p.method << ":analytic";
    CompareOptions co;
    co.mask = truth->mask;
    co.threshold = tol->threshold;
    co.maps = false;
    Expected<Comparison> cmp = compare_images(ours->image, truth->image, co);
    ASSERT_TRUE(cmp.has_value()) << cmp.error().format();
    // bias_z (a Monte Carlo method against an exact closed form: ao): the suite's global test
    // of the image mean against the method's own variance AOV, the closed form given twice.
    if (tol->metric == "bias_z") {
        ASSERT_TRUE(ours->aovs.count("variance")) << "bias_z needs the method's variance AOV";
        NoiseTestOptions no;
        no.mask = truth->mask;
        const Expected<NoiseTest> nt =
            two_sample_test(ours->image, ours->aovs.at("variance"), truth->image, truth->image, no);
        ASSERT_TRUE(nt.has_value()) << nt.error().format();
        cmp->metrics["bias_z"] = nt->bias_z;
    }
    ComparisonRecord record;
    record.method = p.method;
    record.against = "analytic";
    apply_tolerance(record, *cmp, *tol);
    EXPECT_EQ(record.verdict, Verdict::pass)
        << record.reason << "\n  " << tol->metric << " = " << record.value << ", limit "
        << tol->limit << (tol->from_scene ? " (the scene's)" : " (the suite's default)") << ": "
        << tol->why;
}

INSTANTIATE_TEST_SUITE_P(Calibration, MethodOnCalibrationScene,
                         ::testing::ValuesIn(planned_pairs()), pair_name);

// The matrix must not shrink quietly: every method runs at least one calibration scene, and a
// scene the planner stopped running for every method would drop out of the list above.
TEST(CalibrationMatrix, EveryMethodRunsSomeCalibrationScene) {
    const std::vector<MethodScene> pairs = planned_pairs();
    for (const Method* m : registry().method_list())
        EXPECT_TRUE(std::any_of(pairs.begin(), pairs.end(),
                                [&](const MethodScene& p) { return p.method == m->name(); }))
            << m->name() << " runs no calibration scene";
    std::vector<fs::path> files;
    for (const MethodScene& p : pairs)
        if (std::find(files.begin(), files.end(), p.file) == files.end()) files.push_back(p.file);
    EXPECT_EQ(files.size(), calibration_files().size()) << "a calibration scene no method runs";
    EXPECT_FALSE(files.empty());
}

} // namespace
} // namespace cl
