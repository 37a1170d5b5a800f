// Two-sided surfaces in radiosity (reliability issue, part 5): every method shades both sides of
// a surface (core/shading/brdf.h: the normal turned toward the viewer; raytrace and pathtrace
// flip it at each hit), and radiosity meshes a back side that receives direct light as patches
// of its own (radiosity.cpp parameter block). A quad lit and seen from its back used to be
// black: one-sided patches, and a camera ray on a back face displayed 0.

#include "core/radiosity/hemicube.h"
#include "core/radiosity/radiosity.h"
#include "core/raytrace/pathtrace.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "tests/radiosity/radiosity_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

namespace cl {
namespace {

using radiosity_test::from_text;
using radiosity_test::load;

RenderResult render(const Method& m, const Scene& s,
                    const std::map<std::string, std::string>& knobs) {
    return radiosity_test::render_with(m, s, knobs);
}

struct Difference {
    double max_rel = 0.0;  ///< over values where the reference is > 0
    double mean_rel = 0.0; ///< |sum a - sum b| / sum b over those values
    int compared = 0;
    int only_in_test = 0; ///< values > 0 in the test where the reference is 0
};

/// A counter of r, 0 when the method does not report it.
double counter(const RenderResult& r, const std::string& name) {
    const auto it = r.counters.find(name);
    return it == r.counters.end() ? 0.0 : it->second;
}

Difference compare(const Image& test, const Image& ref) {
    Difference d;
    double st = 0.0, sr = 0.0;
    for (int y = 0; y < ref.height(); ++y)
        for (int x = 0; x < ref.width(); ++x)
            for (int c = 0; c < 3; ++c) {
                const double a = test.at(x, y, c), b = ref.at(x, y, c);
                if (!(b > 0.0)) {
                    d.only_in_test += a > 0.0 ? 1 : 0;
                    continue;
                }
                d.max_rel = std::max(d.max_rel, std::fabs(a / b - 1.0));
                st += a;
                sr += b;
                ++d.compared;
            }
    d.mean_rel = sr > 0.0 ? std::fabs(st / sr - 1.0) : 0.0;
    return d;
}

TEST(TwoSided, BackLitQuadMatchesRaytrace) {
    // scenes/radiosity/backlit-quad.toml: the light and the camera on the quad's back side. A
    // lone quad has no inter-reflection, so radiosity's default display (direct = gather) is
    // raytrace's direct term per pixel: equal up to the float32 image (2^-24 = 6e-8 relative)
    // and the double hit point; 1e-6 leaves room for both and fails a 1% brighter light. The
    // old one-sided patches gave 0 on every quad pixel (max_rel 1).
    const Scene s = load("scenes/radiosity/backlit-quad.toml");
    const RenderResult rt = render(*make_raytrace_method(), s, {});
    const RenderResult rad = render(RadiosityMethod{}, s, {});
    const Difference d = compare(rad.image, rt.image);
    std::printf("back-lit quad, radiosity (gather) vs raytrace: max_rel %.3g over %d values, "
                "%d values lit only in radiosity, %g back patches\n",
                d.max_rel, d.compared, d.only_in_test, counter(rad, "back_patches"));
    EXPECT_GT(d.compared, 3 * 500) << "the quad covers a good part of the view";
    EXPECT_LT(d.max_rel, 1e-6);
    EXPECT_EQ(d.only_in_test, 0);
    EXPECT_GT(counter(rad, "back_patches"), 0.0) << "the lit back side has patches";
}

TEST(TwoSided, BackLitQuadPatchesCarryTheDirectLight) {
    // direct = patches shows the back patches' interpolated radiosity B = rho H (the first
    // gather on the back side): the discretisation error of interpolated direct light
    // (radiosity_direct_test.cpp measures it on a front-lit floor: first order at the border).
    // Measured at patch_size 0.25: mean_rel 2.7e-4 and max_rel 0.15 (a border pixel); bounds
    // 1e-2 and 0.25 leave margin, and a black back side (the old code) gives 1.
    const Scene s = load("scenes/radiosity/backlit-quad.toml");
    const RenderResult rt = render(*make_raytrace_method(), s, {});
    const RenderResult rad = render(RadiosityMethod{}, s, {{"direct", "patches"}});
    const Difference d = compare(rad.image, rt.image);
    std::printf("back-lit quad, radiosity (patches) vs raytrace: mean_rel %.3g, max_rel %.3g\n",
                d.mean_rel, d.max_rel);
    EXPECT_LT(d.mean_rel, 1e-2);
    EXPECT_LT(d.max_rel, 0.25);
}

TEST(TwoSided, FrontViewOfTheBackLitQuadIsDark) {
    // The same quad seen from its front (camera moved through the plane): the light is behind
    // the surface there, so raytrace shows 0 and so must radiosity (the back patches must not
    // light the front side, and a front patch must not see its own back).
    Scene s = load("scenes/radiosity/backlit-quad.toml");
    s.camera.position = Vec3(0.3, -1.6, 2.5);
    const RenderResult rt = render(*make_raytrace_method(), s, {});
    const RenderResult rad = render(RadiosityMethod{}, s, {});
    for (const RenderResult* r : {&rt, &rad}) {
        double sum = 0.0;
        for (int y = 0; y < s.image.height; ++y)
            for (int x = 0; x < s.image.width; ++x)
                sum += r->image.at(x, y, 0);
        EXPECT_EQ(sum, 0.0);
    }
}

TEST(TwoSided, CornellBlocksStayClosed) {
    // The Cornell box's back sides are all dark: the walls' outsides face away from the light,
    // the blocks' insides are closed off by their tops and the floor. So no back side is
    // meshed, the system is the one-sided one and the golden image stays bit for bit. Found
    // with the analytic kernel's one ray per point (aimed below a point's horizon, it left the
    // blocks through their own sides), 100 inner block patches were meshed at patch_size 0.1
    // and the image moved by up to 1.2e-3.
    const Scene s = load("scenes/radiosity/cornell-box.toml");
    const RenderResult r = render(
        RadiosityMethod{}, s,
        {{"patch_size", "0.1"}, {"form_factor", "analytic"}, {"samples", "4"}, {"bounces", "4"}});
    EXPECT_EQ(counter(r, "back_patches"), 0.0);
    EXPECT_GT(counter(r, "rays_back_side"), 0.0) << "the blocks' insides were tested";
}

TEST(TwoSided, HemicubeSeesTheSideThatFacesIt) {
    // Both sides of a square 1 m above x, its back (facing x) listed first: the two polygons
    // coincide, so with both drawn the first one written wins every depth tie and x would see
    // the side turned away from it (an occluder receiving nothing: F = 0). Marked two-sided,
    // the one seen from behind is not drawn and x sees its front: F = the contour value to
    // the hemicube's aliasing (res 256, a polygon ~100 texels across: < 5e-3,
    // radiosity_form_factor_test.cpp).
    using namespace radiosity;
    const Vec3 x(0.5, 0.5, 0.0), n(0.0, 0.0, 1.0);
    const Polygon up = make_parallelogram({0, 0, 1}, {1, 0, 0}, {0, 1, 0});   // faces +z
    const Polygon down = make_parallelogram({0, 0, 1}, {0, 1, 0}, {1, 0, 0}); // faces -z, x
    const double exact = point_to_polygon(x, n, down);
    Hemicube hc(256);
    std::vector<double> one_sided(2, 0.0), two_sided(2, 0.0);
    hc.accumulate(x, n, {up, down}, {0, 1}, -1, {7, 7}, 1.0, one_sided);
    hc.accumulate(x, n, {up, down}, {0, 1}, -1, {7, 7}, 1.0, two_sided, {1, 1});
    std::printf("hemicube, both sides of a square: one-sided draw %.6f, two-sided %.6f, exact "
                "%.6f\n",
                one_sided[1], two_sided[1], exact);
    EXPECT_EQ(one_sided[1], 0.0) << "the tie went to the first side drawn";
    EXPECT_EQ(two_sided[0], 0.0);
    EXPECT_NEAR(two_sided[1] / exact, 1.0, 5e-3);
}

// A panel lit on its back side (the top: u x v points down) by a narrow spot, and a wall beside
// it whose front (u x v = -X) faces the panel but lies outside the cone (the spot's axis is 1.2 m
// away at 0.9 m below the light: atan(1.2 / 1.9) = 32.3 deg > 30), so the wall sees only light
// reflected by the panel's back: one bounce, which pathtrace gives with bounces = 1.
const char* k_panel_and_wall = R"(
format = 1
name = "panel-and-wall"
[image]
width = 32
height = 32
[camera]
position = [-1.5, 1.4, 1.2]
look_at = [1.2, 0.6, 0.0]
fov = 50.0
[material.grey]
type = "lambert"
albedo = [0.8, 0.8, 0.8]
[[light]]
type = "spot"
position = [0.0, 2.0, 0.0]
direction = [0.0, -1.0, 0.0]
cone = 30.0
blend = 0.1
intensity = [20.0, 20.0, 20.0]
[[object]]
type = "quad"
name = "panel"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [1.6, 0.0, 0.0]
v = [0.0, 0.0, 1.6]
[[object]]
type = "quad"
name = "wall"
material = "grey"
position = [1.2, 0.6, 0.0]
u = [0.0, 0.0, 1.6]
v = [0.0, 1.0, 0.0]
)";

TEST(TwoSided, LightReflectedByABackSideReachesTheWall) {
    // The wall's radiance is all indirect: one bounce off the panel's lit back, the count of
    // both renders (bounces = 1; converged radiosity adds the panel -> wall -> panel -> wall
    // path, +1.3% here). Radiosity at patch_size 0.1 against pathtrace at 256 spp: the mean
    // over the wall's pixels. Measured -0.12% (+0.05% against 4096 spp: the 256-spp mean's
    // noise is ~0.15%, and 0.2 / 0.1 / 0.05 m patches give +0.06 / -0.12 / -0.13%); 2% leaves
    // room for both and fails a wall lit by a panel twice as bright or not at all (the old
    // code: 0, the panel's back had no patches).
    const Scene s = from_text(k_panel_and_wall);
    const RenderResult pt = render(*make_pathtrace_method(), s, {{"bounces", "1"}, {"spp", "256"}});
    const RenderResult rad =
        render(RadiosityMethod{}, s,
               {{"patch_size", "0.1"}, {"form_factor", "analytic"}, {"bounces", "1"}});
    // The wall's pixels: dark in raytrace (no direct light reaches the wall; the panel is lit
    // directly) but lit in either GI image (the background is 0 in all three).
    const RenderResult rt = render(*make_raytrace_method(), s, {});
    double sp = 0.0, sr = 0.0;
    int wall = 0;
    for (int y = 0; y < s.image.height; ++y)
        for (int x = 0; x < s.image.width; ++x) {
            if (rt.image.at(x, y, 0) > 0.0f) continue; // the panel (direct light)
            if (!(pt.image.at(x, y, 0) > 0.0f) && !(rad.image.at(x, y, 0) > 0.0f)) continue;
            sp += pt.image.at(x, y, 0);
            sr += rad.image.at(x, y, 0);
            ++wall;
        }
    std::printf("wall lit by the panel's back: %d pixels, mean radiosity %.5g, pathtrace %.5g "
                "(%+.2f%%)\n",
                wall, sr / std::max(wall, 1), sp / std::max(wall, 1),
                sp > 0.0 ? 100.0 * (sr / sp - 1.0) : 0.0);
    EXPECT_GT(wall, 100);
    ASSERT_GT(sp, 0.0);
    EXPECT_NEAR(sr / sp, 1.0, 2e-2);
    // The same with hemicube form factors (the back patches drawn from their front only), at
    // 0.2 m patches and 64-texel faces to keep the test short (measured +0.36%).
    const RenderResult hc = render(RadiosityMethod{}, s,
                                   {{"patch_size", "0.2"},
                                    {"form_factor", "hemicube"},
                                    {"hemicube_res", "64"},
                                    {"bounces", "1"}});
    double sh = 0.0;
    for (int y = 0; y < s.image.height; ++y)
        for (int x = 0; x < s.image.width; ++x)
            if (!(rt.image.at(x, y, 0) > 0.0f) &&
                (pt.image.at(x, y, 0) > 0.0f || rad.image.at(x, y, 0) > 0.0f))
                sh += hc.image.at(x, y, 0);
    std::printf("  hemicube: %+.2f%%\n", 100.0 * (sh / sp - 1.0));
    EXPECT_NEAR(sh / sp, 1.0, 2e-2);
}

} // namespace
} // namespace cl
