// The Cornell box (scenes/radiosity/cornell-box.toml) against pathtrace at the same bounce
// count: radiosity with bounces = 4 (direct + exactly 4 indirect bounces, the pathtrace
// convention; radiosity.cpp parameter block) and direct = gather against pathtrace bounces = 4
// at high spp, as an error-vs-time table over patch_size x form_factor x solver.
//
// A measurement, not a check: DISABLED_ so CI does not spend its ~2 minutes. Run it with
//   build/<you>/tests/radiosity/cl_radiosity_tests --gtest_also_run_disabled_tests
//       --gtest_filter='CornellTable.*'   (one command line)
// Metrics over pixel channels whose reference is above 1% of the image mean (dark contact
// shadows would otherwise divide by noise): mean_rel and max_rel of |a - b| / b, and the bias
// sum a / sum b - 1. The reference's own noise is printed: the mean over the same channels of
// sqrt(variance AOV) / b (pathtrace.cpp: the sample variance of the pixel mean; an upper bound
// for the Sobol sampler), so a mean_rel near it is noise, not radiosity error.

#include "core/radiosity/radiosity.h"
#include "core/raytrace/pathtrace.h"
#include "core/scene/loader.h"
#include "tests/radiosity/radiosity_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace cl {
namespace {

using radiosity_test::options_of;

struct Errors {
    double mean_rel = 0, max_rel = 0, bias = 0;
};

Errors errors(const Image& a, const Image& b) {
    double total = 0.0;
    for (int y = 0; y < b.height(); ++y)
        for (int x = 0; x < b.width(); ++x)
            for (int c = 0; c < 3; ++c)
                total += b.at(x, y, c);
    const double floor = 0.01 * total / (3.0 * b.width() * b.height());
    Errors e;
    double sa = 0, sb = 0;
    int n = 0;
    for (int y = 0; y < b.height(); ++y)
        for (int x = 0; x < b.width(); ++x)
            for (int c = 0; c < 3; ++c) {
                const double va = a.at(x, y, c), vb = b.at(x, y, c);
                sa += va;
                sb += vb;
                if (vb <= floor) continue;
                const double r = std::fabs(va - vb) / vb;
                e.mean_rel += r;
                e.max_rel = std::max(e.max_rel, r);
                ++n;
            }
    e.mean_rel /= std::max(1, n);
    e.bias = sa / sb - 1.0;
    return e;
}

TEST(CornellTable, DISABLED_ErrorVersusTimeAgainstPathtrace) {
    auto s = load_scene(std::string(CL_SOURCE_DIR) + "/scenes/radiosity/cornell-box.toml");
    ASSERT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    const Scene& scene = *s;
    constexpr int pt_spp = 1024;
    auto ref = make_pathtrace_method()->render(
        scene, options_of({{"bounces", "4"}, {"spp", std::to_string(pt_spp)}}));
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    {
        const Image& var = ref->aovs.at("variance");
        const Image& b = ref->image;
        double total = 0.0, noise = 0.0;
        int n = 0;
        for (int y = 0; y < b.height(); ++y)
            for (int x = 0; x < b.width(); ++x)
                for (int c = 0; c < 3; ++c)
                    total += b.at(x, y, c);
        const double floor = 0.01 * total / (3.0 * b.width() * b.height());
        for (int y = 0; y < b.height(); ++y)
            for (int x = 0; x < b.width(); ++x)
                for (int c = 0; c < 3; ++c)
                    if (b.at(x, y, c) > floor) {
                        noise += std::sqrt(var.at(x, y, c)) / b.at(x, y, c);
                        ++n;
                    }
        std::printf("reference: pathtrace bounces 4, %d spp, %.1f s; its noise (mean sigma/value) "
                    "%.2e\n",
                    pt_spp, ref->wall_seconds, noise / std::max(1, n));
    }
    std::printf("%-10s %-9s %-12s %7s %8s %8s %8s %8s %9s %9s %9s\n", "patch_size", "ff", "solver",
                "patches", "ff_s", "solve_s", "wall_s", "iters", "mean_rel", "max_rel", "bias");
    const RadiosityMethod radiosity;
    auto row = [&](const char* ps, const char* ff, const char* solver) {
        auto r = radiosity.render(scene, options_of({{"patch_size", ps},
                                                     {"form_factor", ff},
                                                     {"solver", solver},
                                                     {"samples", "4"},
                                                     {"hemicube_res", "64"},
                                                     {"bounces", "4"}}));
        ASSERT_TRUE(r.has_value()) << r.error().format();
        const Errors e = errors(r->image, ref->image);
        std::printf("%-10s %-9s %-12s %7.0f %8.3f %8.4f %8.3f %8.0f %9.2e %9.2e %+9.2e\n", ps, ff,
                    solver, r->counters.at("patches"), r->counters.at("form_factor_seconds"),
                    r->counters.at("solve_seconds"), r->wall_seconds,
                    r->counters.at("solver_iterations"), e.mean_rel, e.max_rel, e.bias);
        std::fflush(stdout);
    };
    for (const char* ps : {"0.2", "0.14", "0.1"})
        for (const char* ff : {"raycast", "analytic", "hemicube"})
            row(ps, ff, "gauss-seidel");
    // bounces = 4 runs exactly 4 Jacobi updates whatever the solver knob: the solvers are
    // timed on the converged system (bounces = "all", the default) instead, against the same 4-bounce reference
    // (the difference is the 5th+ bounces, printed as the bias change).
    for (const char* solver : {"jacobi", "gauss-seidel", "southwell", "direct"}) {
        auto r = radiosity.render(scene, options_of({{"patch_size", "0.1"},
                                                     {"form_factor", "analytic"},
                                                     {"solver", solver},
                                                     {"samples", "4"}}));
        ASSERT_TRUE(r.has_value()) << r.error().format();
        const Errors e = errors(r->image, ref->image);
        std::printf("%-10s %-9s %-12s %7.0f %8.3f %8.4f %8.3f %8.0f %9.2e %9.2e %+9.2e  "
                    "(converged)\n",
                    "0.1", "analytic", solver, r->counters.at("patches"),
                    r->counters.at("form_factor_seconds"), r->counters.at("solve_seconds"),
                    r->wall_seconds, r->counters.at("solver_iterations"), e.mean_rel, e.max_rel,
                    e.bias);
        std::fflush(stdout);
    }
}

} // namespace
} // namespace cl
