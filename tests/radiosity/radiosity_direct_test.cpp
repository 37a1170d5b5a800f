// direct = gather / patches and the bounces knob (core/radiosity/radiosity.cpp parameter
// block): gather shows a lit plane at the closed form to float rounding, patches shows the
// discretisation error of interpolated direct light, the split counts nothing twice (a closed
// box lit from inside: both converge to the same mean as the patches shrink), and bounces = k
// is the k-bounce truncated series of the furnace.

#include "core/base/parallel.h"
#include "core/radiosity/radiosity.h"
#include "core/raytrace/camera.h"
#include "core/scene/loader.h"
#include "tests/radiosity/radiosity_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

namespace cl {
namespace {

using radiosity_test::from_text;

RenderResult render(const Scene& s, const std::map<std::string, std::string>& knobs) {
    return radiosity_test::render_with(RadiosityMethod{}, s, knobs);
}

double mean(const Image& im, int c) {
    double sum = 0.0;
    for (int y = 0; y < im.height(); ++y)
        for (int x = 0; x < im.width(); ++x)
            sum += im.at(x, y, c);
    return sum / (double(im.width()) * im.height());
}

// A 4 x 4 m floor (y = 0, front +y) under a point light at height 1 (off centre, so the
// irradiance varies in both directions), seen from above.
const char* point_over_plane = R"(
format = 1
name = "point-plane"
[image]
width = 24
height = 24
[camera]
position = [0.1, 3.0, 0.2]
look_at = [0.0, 0.0, 0.0]
fov = 60.0
[material.grey]
type = "lambert"
albedo = [0.7, 0.5, 0.3]
[[light]]
type = "point"
position = [0.3, 1.0, -0.2]
intensity = [2.0, 2.0, 2.0]
[[object]]
type = "quad"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [0.0, 0.0, 4.0]
v = [4.0, 0.0, 0.0]
)";

/// rho/pi I cos / r^2 at the floor point under pixel (x, y)'s centre ray (the camera's ray,
/// core/raytrace/camera.h, intersected with y = 0 in double); 0 when the ray misses the floor.
double closed_form_point(const Scene& s, int x, int y, int c, bool& on_floor) {
    const rt::CameraSetup cam(s);
    const rt::Ray ray = cam.ray(x + 0.5, y + 0.5);
    const double t = -ray.o.y / ray.d.y;
    const Vec3 p = ray.o + ray.d * t;
    on_floor = t > 0.0 && std::fabs(p.x) < 2.0 && std::fabs(p.z) < 2.0;
    const Vec3 to = Vec3(0.3, 1.0, -0.2) - p;
    const double r2 = dot(to, to), cos_theta = to.y / std::sqrt(r2);
    const double rho[3] = {0.7, 0.5, 0.3};
    return rho[c] / std::numbers::pi * 2.0 * cos_theta / r2;
}

TEST(DirectGather, PointLightOnAPlaneIsTheClosedFormPerPixel) {
    // Alone, the floor has F = 0 (no other patch): R = 0 and the gathered image is E/pi (0)
    // plus the direct term evaluated at the pixel's hit point, which is the closed form up to
    // the float32 image (2^-24 = 6e-8 relative) and the double hit point (Embree's float ray
    // re-solved in double, embree_scene.h: ~1e-15 relative): 1e-6 leaves room for both and
    // fails for a 1% brighter light (checked below). Any patch size gives the same answer.
    const Scene s = from_text(point_over_plane);
    for (const char* patch_size : {"4", "0.25"}) {
        const RenderResult r = render(s, {{"patch_size", patch_size}});
        double worst = 0.0;
        int checked = 0, brighter_fails = 0;
        for (int y = 0; y < s.image.height; ++y)
            for (int x = 0; x < s.image.width; ++x)
                for (int c = 0; c < 3; ++c) {
                    bool on = false;
                    const double e = closed_form_point(s, x, y, c, on);
                    if (!on) continue;
                    const double v = r.image.at(x, y, c);
                    worst = std::max(worst, std::fabs(v / e - 1.0));
                    brighter_fails += std::fabs(1.01 * v / e - 1.0) > 1e-6 ? 1 : 0;
                    ++checked;
                }
        std::printf("gather, patch_size %s: max rel %.2e over %d values\n", patch_size, worst,
                    checked);
        EXPECT_GT(checked, 3 * 200);
        EXPECT_LT(worst, 1e-6) << patch_size;
        EXPECT_EQ(brighter_fails, checked); // can fail
        EXPECT_GT(r.counters.at("rays_shadow_display"), 0.0);
    }
}

TEST(DirectPatches, InterpolatedDirectLightShowsTheDiscretisationError) {
    // direct = patches interpolates patch-averaged direct light. Inside the floor the error is
    // second order, ~(h/r)^2 (the cos / r^2 falloff is not bilinear); at the floor's border a
    // vertex value is the average of the elements on one side only, so there it is first
    // order, ~h |grad E| / E, and dominates the maximum. Asserted: above 1e-3 at both sizes
    // (the closed-form test above would fail on this image), and shrinking at least 1.5x per
    // halving of h (first order gives 2x; measured 0.35 -> 0.16).
    const Scene s = from_text(point_over_plane);
    double prev = 0.0;
    for (const char* patch_size : {"0.5", "0.25"}) {
        const RenderResult r = render(s, {{"patch_size", patch_size}, {"direct", "patches"}});
        double worst = 0.0;
        for (int y = 0; y < s.image.height; ++y)
            for (int x = 0; x < s.image.width; ++x) {
                bool on = false;
                const double e = closed_form_point(s, x, y, 0, on);
                if (on) worst = std::max(worst, std::fabs(r.image.at(x, y, 0) / e - 1.0));
            }
        std::printf("patches, patch_size %s: max rel %.3e\n", patch_size, worst);
        EXPECT_GT(worst, 1e-3) << patch_size;
        if (prev > 0.0) {
            EXPECT_LT(worst * 1.5, prev);
        }
        prev = worst;
    }
}

// A closed 2 m box of inward quads (white, rho 0.6) with a point light inside, the camera
// inside too: every camera pixel sees a wall and half or more of the light is indirect.
const char* lit_box = R"(
format = 1
name = "lit-box"
[image]
width = 16
height = 16
[camera]
position = [0.3, -0.2, 0.4]
look_at = [-0.5, 0.3, -1.0]
fov = 100.0
[material.white]
type = "lambert"
albedo = [0.6, 0.6, 0.6]
[[light]]
type = "point"
position = [0.2, 0.5, -0.1]
intensity = [1.0, 1.0, 1.0]
[[object]]
type = "quad"
material = "white"
position = [0.0, -1.0, 0.0]
u = [0.0, 0.0, 2.0]
v = [2.0, 0.0, 0.0]
[[object]]
type = "quad"
material = "white"
position = [0.0, 1.0, 0.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 0.0, 2.0]
[[object]]
type = "quad"
material = "white"
position = [-1.0, 0.0, 0.0]
u = [0.0, 2.0, 0.0]
v = [0.0, 0.0, 2.0]
[[object]]
type = "quad"
material = "white"
position = [1.0, 0.0, 0.0]
u = [0.0, 0.0, 2.0]
v = [0.0, 2.0, 0.0]
[[object]]
type = "quad"
material = "white"
position = [0.0, 0.0, -1.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
[[object]]
type = "quad"
material = "white"
position = [0.0, 0.0, 1.0]
u = [0.0, 2.0, 0.0]
v = [2.0, 0.0, 0.0]
)";

/// Mean over the pixel centres of the direct light alone in lit_box: rho/pi I cos / r^2 at
/// the wall point each camera ray meets (a convex box seen from inside: the first wall along
/// the ray, always visible from the light), in double.
double lit_box_direct_mean(const Scene& s) {
    const rt::CameraSetup cam(s);
    const Vec3 light(0.2, 0.5, -0.1);
    double sum = 0.0;
    for (int y = 0; y < s.image.height; ++y)
        for (int x = 0; x < s.image.width; ++x) {
            const rt::Ray ray = cam.ray(x + 0.5, y + 0.5);
            double t = std::numeric_limits<double>::infinity();
            Vec3 n;
            for (int a = 0; a < 3; ++a) {
                if (ray.d[a] == 0.0) continue;
                const double wall = ray.d[a] > 0.0 ? 1.0 : -1.0;
                const double ta = (wall - ray.o[a]) / ray.d[a];
                if (ta < t) {
                    t = ta;
                    n = Vec3(0.0);
                    n[a] = -wall; // inward
                }
            }
            const Vec3 to = light - (ray.o + ray.d * t);
            const double r2 = dot(to, to);
            sum += 0.6 / std::numbers::pi * 1.0 * std::max(0.0, dot(n, to)) / std::sqrt(r2) / r2;
        }
    return sum / (double(s.image.width) * s.image.height);
}

TEST(DirectGather, ClosedLitBoxCountsNothingTwice) {
    // Both modes solve the same system; they differ only in how the direct part is shown
    // (pointwise vs interpolated patch averages), a discretisation error that shrinks with the
    // patch size, so their image means converge together. Double counting (gather adding the
    // direct light on top of the full B instead of R) would keep them apart by the image mean
    // of the direct light (closed form above), at every patch size. Asserted: the gap shrinks
    // from 0.5 m to 0.25 m and is below 2e-2 at 0.25 m (the patches' interpolation error of
    // the direct term, ~(h/r)^2 = 6e-2 at worst with r ~ 1 m, averaged over the image and
    // partly cancelling; measured values printed); a double count exceeds 2e-2 (checked).
    const Scene s = from_text(lit_box);
    const double direct_mean = lit_box_direct_mean(s);
    double gap = 1.0;
    for (const char* patch_size : {"0.5", "0.25"}) {
        const std::map<std::string, std::string> common{
            {"patch_size", patch_size}, {"form_factor", "analytic"}, {"samples", "4"}};
        auto g = common, p = common;
        g["direct"] = "gather";
        p["direct"] = "patches";
        const RenderResult rg = render(s, g), rp = render(s, p);
        const double mg = mean(rg.image, 0), mp = mean(rp.image, 0);
        const double this_gap = std::fabs(mg / mp - 1.0);
        const double doubled_gap = std::fabs((mg + direct_mean) / mp - 1.0);
        std::printf("lit box, patch_size %s: mean gather %.6f patches %.6f gap %.3e; direct "
                    "mean %.6f (a double count would give a gap of %.3e)\n",
                    patch_size, mg, mp, this_gap, direct_mean, doubled_gap);
        EXPECT_LT(this_gap, gap) << patch_size;
        EXPECT_GT(doubled_gap, 2e-2) << patch_size; // can fail
        gap = this_gap;
    }
    EXPECT_LT(gap, 2e-2);
}

TEST(Bounces, FurnaceBoxIsTheTruncatedSeriesInsideTheRowSumBracket) {
    // bounces = k: B^(k) = E sum_{i=0..k} (rho F)^i 1 (k Jacobi updates from the source), and
    // with row sums of F in [s_min, s_max] (F >= 0) each term lies between (rho s_min)^i and
    // (rho s_max)^i, so every patch, and every Gouraud pixel (a convex combination), lies in
    //     [L_e sum_{i<=k} (rho s_min)^i, L_e sum_{i<=k} (rho s_max)^i]   (displayed B / pi).
    // gather shows L_e + R/pi with R = rho F B^(k-1): the same series, the same bracket. The
    // k = 0 term of pathtrace's convention (furnace.toml: L_b = E sum_{i=0..b} rho^i) is the
    // same count. Slack: the float image, 2^-24 relative. Can fail: k + 1 bounces lie outside
    // k's bracket (the extra term rho^(k+1) L_e is 0.066 here, the bracket ~1e-3 wide).
    auto loaded = load_scene(std::string(CL_SOURCE_DIR) + "/scenes/radiosity/furnace-box.toml");
    ASSERT_TRUE(loaded.has_value());
    const Scene& s = *loaded;
    const double rho = 0.9, le = 0.1, float_rounding = 6e-8;
    for (const char* direct : {"gather", "patches"})
        for (int k : {1, 3}) {
            auto run = [&](int b) {
                return render(s, {{"form_factor", "analytic"},
                                  {"samples", "16"},
                                  {"patch_size", "0.5"},
                                  {"direct", direct},
                                  {"bounces", std::to_string(b)}});
            };
            const RenderResult r = run(k), next = run(k + 1);
            const double smin = r.counters.at("row_sum_min"), smax = r.counters.at("row_sum_max");
            double lo = 0.0, hi = 0.0;
            for (int i = 0; i <= k; ++i) {
                lo += le * std::pow(rho * smin, i);
                hi += le * std::pow(rho * smax, i);
            }
            lo *= 1 - float_rounding;
            hi *= 1 + float_rounding;
            int outside = 0, next_inside = 0;
            for (int y = 0; y < s.image.height; ++y)
                for (int x = 0; x < s.image.width; ++x) {
                    const double v = r.image.at(x, y, 0), w = next.image.at(x, y, 0);
                    outside += (v >= lo && v <= hi) ? 0 : 1;
                    next_inside += (w >= lo && w <= hi) ? 1 : 0;
                }
            std::printf("%s bounces %d: bracket [%.7f, %.7f], pixel (0,0) %.7f\n", direct, k, lo,
                        hi, r.image.at(0, 0, 0));
            EXPECT_EQ(outside, 0) << direct << " " << k;
            EXPECT_EQ(next_inside, 0) << direct << " " << k; // can fail
            EXPECT_EQ(r.counters.at("bounces"), double(k));
            EXPECT_EQ(r.counters.at("solver_iterations"), double(k));
        }
}

TEST(DirectGather, AreaLightSamplesGiveTheSameBitsForOneAndTwoThreads) {
    // The area-light jitter comes from Rng::for_sample(pixel, sample) as in raytrace, never
    // from a shared stream, so the threads cannot change it (house rule: same bits). Can
    // fail: a different light_samples gives a different image.
    Scene s = from_text(point_over_plane);
    Light area;
    area.shape = AreaLight{{0.0, 1.0, 0.0}, {0.5, 0.0, 0.0}, {0.0, 0.0, 0.5}, {2.0, 2.0, 2.0}};
    s.lights.push_back(area);
    const std::map<std::string, std::string> k{{"patch_size", "0.5"}, {"light_samples", "9"}};
    set_thread_count(1);
    const RenderResult a = render(s, k);
    set_thread_count(2);
    const RenderResult b = render(s, k);
    set_thread_count(0);
    auto k4 = k;
    k4["light_samples"] = "4";
    const RenderResult c = render(s, k4);
    ASSERT_EQ(a.image.data().size(), b.image.data().size());
    EXPECT_EQ(std::memcmp(a.image.data().data(), b.image.data().data(),
                          a.image.data().size() * sizeof(float)),
              0);
    EXPECT_NE(std::memcmp(a.image.data().data(), c.image.data().data(),
                          a.image.data().size() * sizeof(float)),
              0);
}

} // namespace
} // namespace cl
