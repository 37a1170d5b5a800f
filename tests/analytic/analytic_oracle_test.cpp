// The analytic oracle: its closed forms against published values, its images against the
// calibration scenes' hand-derived probes, and the reasons it gives for scenes it cannot solve.

#include "oracles/analytic/analytic.h"
#include "oracles/analytic/closed_forms.h"
#include "tests/analytic/calibration_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace cl {
namespace {

using namespace cl::testing;

/// The probes below were computed with python3 in float64 and pasted with 9 significant
/// digits: 1e-8 relative covers the pasting; the oracle itself is double throughout.
constexpr double probe_rel_tol = 1e-8;

Reference render(const Scene& s) {
    AnalyticOracle o;
    auto r = o.render(s, Quality::ci, {});
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : Reference{};
}

void expect_pixel(const Reference& r, int x, int y, Rgb v, double tol = probe_rel_tol) {
    ASSERT_FALSE(r.image.empty());
    const Vec3f p = r.image.rgb(x, y);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(p[c], v[c], tol * std::max(1.0, std::fabs(v[c])) + 6e-8 * std::fabs(v[c]))
            << "pixel " << x << "," << y << " channel " << c; // + float32 image storage (2^-24)
    EXPECT_EQ(r.mask.at(x, y, 0), 1.0f);
}

TEST(ClosedForms, PointLightOnPlaneRT11) {
    EXPECT_DOUBLE_EQ(analytic::point_irradiance_on_plane(100, 2, 0), 25.0);
    EXPECT_NEAR(analytic::point_irradiance_on_plane(100, 2, 1), 17.88854382, 1e-8);
    EXPECT_NEAR(analytic::point_irradiance_on_plane(100, 2, 2), 8.838834765, 1e-9);
    EXPECT_NEAR(analytic::point_irradiance_on_plane(100, 2, 10), 0.1885732069, 1e-10);
    EXPECT_NEAR(analytic::point_irradiance_on_plane(100, 1e-3, 0), 1e8, 1e-6);
    EXPECT_NEAR(analytic::point_irradiance_on_plane(100, 1e3, 0), 1e-4, 1e-16);
}

TEST(ClosedForms, FresnelRT9) {
    const double d = 3.14159265358979323846 / 180;
    EXPECT_NEAR(analytic::fresnel_unpolarised(1.0, 1.0, 1.5), 0.04, 1e-16);
    EXPECT_NEAR(analytic::fresnel_unpolarised(std::cos(80 * d), 1.0, 1.5), 0.3877043547, 1e-10);
    EXPECT_NEAR(analytic::fresnel_unpolarised(std::cos(89 * d), 1.0, 1.5), 0.9041849498, 1e-10);
    EXPECT_NEAR(analytic::fresnel_unpolarised(std::cos(41.81 * d), 1.5, 1.0), 0.9798553651, 1e-10);
    EXPECT_EQ(analytic::fresnel_unpolarised(std::cos(41.82 * d), 1.5, 1.0), 1.0);
}

TEST(ClosedForms, SlabSeriesAndEnergy) {
    // (1 - 0.04)/(1 + 0.04) = 0.96/1.04 = 12/13.
    EXPECT_NEAR(analytic::slab_transmittance(0.04, 1.0), 12.0 / 13.0, 1e-15);
    // Explicit partial sums of (1-F)^2 sum F^(2m) converge to it.
    double sum = 0, fm = 1;
    for (int m = 0; m < 40; ++m, fm *= 0.04 * 0.04)
        sum += 0.96 * 0.96 * fm;
    EXPECT_NEAR(sum, 12.0 / 13.0, 1e-15);
    for (double f : {0.04, 0.1, 0.5, 0.9})
        EXPECT_NEAR(f + analytic::slab_transmittance(f, 1) + analytic::slab_back_reflectance(f, 1),
                    1.0, 1e-15);
}

TEST(ClosedForms, FurnaceRAD6) {
    EXPECT_NEAR(analytic::furnace_radiance(1, 0.9), 10, 1e-12);
    EXPECT_NEAR(analytic::furnace_radiance(1, 0.999), 1000, 1e-9);
    // RAD-6's table rounds this one to 128.5; exactly it is 64 / (127/255) = 16320/127.
    EXPECT_NEAR(analytic::furnace_radiance(64, 128.0 / 255.0), 16320.0 / 127.0, 1e-12);
}

/// F by quadrature, independent of the closed form: composite Gauss-Legendre (8 points per
/// panel, `panels` x `panels` panels) of cos(theta) cos(theta') / (pi r^2) = h^2 / (pi r^4)
/// over [x0, x1] x [y0, y1], the receiving point at the origin, height h. The integrand is
/// analytic on the rectangle (r >= h > 0), so the composite rule converges geometrically:
/// 64 x 64 panels of 8 points leave < 1e-14 relative for the rectangles below (checked by
/// halving the panel count: the results agree to that).
double view_factor_by_quadrature(double x0, double x1, double y0, double y1, double h,
                                 int panels = 64) {
    static constexpr double gx[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                     0.9602898564975363};
    static constexpr double gw[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                     0.1012285362903763};
    const double pi = 3.14159265358979323846;
    double sum = 0;
    const double dx = (x1 - x0) / panels, dy = (y1 - y0) / panels;
    for (int a = 0; a < panels; ++a)
        for (int b = 0; b < panels; ++b)
            for (int i = 0; i < 8; ++i)
                for (int j = 0; j < 8; ++j) {
                    const double u = i < 4 ? -gx[3 - i] : gx[i - 4], wu = gw[i < 4 ? 3 - i : i - 4];
                    const double v = j < 4 ? -gx[3 - j] : gx[j - 4], wv = gw[j < 4 ? 3 - j : j - 4];
                    const double x = x0 + dx * (a + 0.5 + 0.5 * u),
                                 y = y0 + dy * (b + 0.5 + 0.5 * v);
                    const double r2 = x * x + y * y + h * h;
                    sum += wu * wv * 0.25 * dx * dy * h * h / (pi * r2 * r2);
                }
    return sum;
}

// The point-to-parallel-rectangle view factor (Howell B-3, four signed sub-rectangles) against
// direct quadrature, with the foot of the point inside, outside, on an edge and at a corner.
TEST(ClosedForms, ParallelRectangleViewFactorMatchesQuadrature) {
    // Quadrature (< 1e-14) against a closed form evaluated in double (a few ulps of the
    // atan/sqrt terms, summed with alternating signs): 1e-12 relative.
    constexpr double view_factor_tol = 1e-12;
    struct Case {
        double x0, x1, y0, y1, h;
    };
    for (const Case& c : {Case{-0.4, 0.4, -0.25, 0.25, 1.0}, Case{0.3, 1.1, -0.2, 0.3, 1.0},
                          Case{-2.0, -0.5, 0.1, 0.9, 0.7}, Case{0.0, 1.0, 0.0, 1.0, 1.0},
                          Case{-0.1, 3.0, 0.0, 0.5, 0.2}, Case{-2, 2, -2, 2, 0.5}}) {
        const double q = view_factor_by_quadrature(c.x0, c.x1, c.y0, c.y1, c.h);
        const double f = analytic::parallel_rectangle_view_factor(c.x0, c.x1, c.y0, c.y1, c.h);
        EXPECT_NEAR(f, q, view_factor_tol * q)
            << c.x0 << " " << c.x1 << " " << c.y0 << " " << c.y1 << " " << c.h;
    }
    // Published corner values: unit square at unit height, F = atan(1/sqrt 2) / (sqrt(2) pi)
    // = 0.1385316; an infinite quadrant sees a quarter of the hemisphere: F -> 1/4.
    EXPECT_NEAR(analytic::corner_view_factor(1, 1, 1),
                std::atan(1 / std::sqrt(2.0)) / (std::sqrt(2.0) * 3.14159265358979323846), 1e-15);
    EXPECT_NEAR(analytic::corner_view_factor(1e9, 1e9, 1), 0.25, 1e-9);
    // A 1% larger emitter side is visible: the closed form is not flat in its arguments.
    const double f = analytic::parallel_rectangle_view_factor(-0.4, 0.4, -0.25, 0.25, 1.0);
    EXPECT_GT(
        std::fabs(analytic::parallel_rectangle_view_factor(-0.404, 0.404, -0.25, 0.25, 1.0) - f),
        1e3 * view_factor_tol * f);
}

// scenes/calibration/area-light.toml built in code: the oracle's image at the probes, whose
// values were derived by quadrature (python3, float64), not by the closed form.
TEST(AnalyticOracle, AreaLightProbes) {
    const Reference r = render(area_light());
    expect_pixel(r, 32, 31, {0.255491014, 0.133068236, 0.0532272945});
    expect_pixel(r, 0, 0, {0.138920609, 0.0723544837, 0.0289417935});
    expect_pixel(r, 63, 63, {0.149948035, 0.078097935, 0.031239174});
    expect_pixel(r, 50, 12, {0.24781011, 0.129067766, 0.0516271063});
    expect_pixel(r, 10, 45, {0.17612676, 0.0917326877, 0.0366930751});
    // Seen from below the light is dark: flip the floor's viewer side by moving the camera
    // under the floor; the plane is two-sided, but the light is then behind it.
    Scene below = area_light();
    below.camera.position = {0, -0.8, 0};
    below.camera.up = {0, 0, 1};
    const Reference b = render(below);
    // Every pixel, not one: a light leaking through anywhere on the underside must show.
    for (int y = 0; y < b.image.height(); y += 3)
        for (int x = 0; x < b.image.width(); x += 3)
            expect_pixel(b, x, y, {0, 0, 0});
}

// camera-grid.toml: the point-sampled image is known by construction (every rectangle covers
// whole pixels, the nearer wins where two overlap), so the oracle's image is checked pixel by
// pixel against that, and a camera one pixel off or with a 2% wider fov must differ.
TEST(AnalyticOracle, CameraGridIsThePointSampledProjection) {
    const Scene s = camera_grid();
    const Reference r = render(s);
    ASSERT_FALSE(r.image.empty());
    const auto rects = camera_grid_rects();
    const auto expected = [&](int i, int j) {
        Rgb v = s.world.background;
        double nearest = 1e300;
        for (const auto& g : rects)
            if (i >= g.i0 && i < g.i1 && j >= g.j0 && j < g.j1 && g.depth < nearest) {
                nearest = g.depth;
                v = g.emission;
            }
        return v;
    };
    for (int j = 0; j < 48; ++j)
        for (int i = 0; i < 64; ++i)
            EXPECT_EQ(r.image.rgb(i, j), Vec3f(expected(i, j))) << i << "," << j;

    // Known-wrong cameras: the pixel count that changes is whole edges of rectangles.
    const auto changed = [&](const Scene& wrong) {
        const Reference w = render(wrong);
        int n = 0;
        for (int j = 0; j < 48; ++j)
            for (int i = 0; i < 64; ++i)
                n += w.image.rgb(i, j) != r.image.rgb(i, j) ? 1 : 0;
        return n;
    };
    Scene shifted = s; // one pixel to the right: the eye and target move by one pixel's width
    const double px = 2 * std::tan(20 * 3.14159265358979323846 / 180) / 48 * 4; // at 4 m
    const Vec3 right = normalize(cross(s.camera.look_at - s.camera.position, s.camera.up));
    shifted.camera.position = s.camera.position + right * px;
    shifted.camera.look_at = s.camera.look_at + right * px;
    EXPECT_GE(changed(shifted), 8); // at least the r0 and r4 columns (3 rows each) move
    Scene wide = s;
    wide.camera.fov = 40 * 1.02;
    EXPECT_GE(changed(wide), 4); // r2's outer column (4 rows) at least
    Scene horizontal = s;        // the vertical fov mistaken for the horizontal one
    horizontal.camera.fov = 2 * std::atan(std::tan(20 * 3.14159265358979323846 / 180) * 0.75) *
                            180 / 3.14159265358979323846;
    EXPECT_GE(changed(horizontal), 20);
}

TEST(AnalyticOracle, LambertPointProbes) {
    const Reference r = render(lambert_point());
    expect_pixel(r, 32, 31, {0.934236903, 0.48658172, 0.194632688});
    expect_pixel(r, 10, 50, {0.488954102, 0.254663595, 0.101865438});
    expect_pixel(r, 45, 20, {0.802187084, 0.417805773, 0.167122309});
    expect_pixel(r, 0, 0, {0.215029772, 0.111994673, 0.0447978693});
    expect_pixel(r, 63, 63, {0.513011974, 0.267193736, 0.106877495});
    EXPECT_EQ(r.provenance.settings.at("model"), "lambert-plane");
}

TEST(AnalyticOracle, LambertDirectionalIsConstant) {
    const Reference r = render(lambert_directional());
    for (int y = 0; y < 64; y += 9)
        for (int x = 0; x < 64; x += 7)
            expect_pixel(r, x, y, {0.407436654, 0.190985932, 0.0636619772});
}

TEST(AnalyticOracle, SpotProbes) {
    const Reference r = render(spot_light());
    expect_pixel(r, 32, 31, {2.25069125, 1.12534563, 0.422004609});
    expect_pixel(r, 58, 31, {1.63188184, 0.815940919, 0.305977845});
    expect_pixel(r, 60, 31, {1.0934498, 0.5467249, 0.205021838});
    expect_pixel(r, 32, 4, {0.81026039, 0.405130195, 0.151923823});
    expect_pixel(r, 5, 5, {0, 0, 0});
}

TEST(AnalyticOracle, MirrorEmitterProbes) {
    const Reference r = render(mirror_emitter());
    expect_pixel(r, 32, 31, {1.4, 1.5, 1.2});
    expect_pixel(r, 20, 40, {1.4, 1.5, 1.2});
    expect_pixel(r, 50, 32, {0.07, 0.1, 0.09});
    expect_pixel(r, 2, 2, {0.1, 0.2, 0.3});
    // The emitter's edge x = 1 is seen at x_mirror = 3/7: column 43.036 (43 is in, 44 out).
    expect_pixel(r, 42, 32, {1.4, 1.5, 1.2});
    expect_pixel(r, 44, 32, {0.07, 0.1, 0.09});
}

TEST(AnalyticOracle, GlassSlabProbes) {
    const Reference r = render(glass_slab_emitter());
    expect_pixel(r, 32, 31, {1.85384615, 2.78461538, 3.71538462});
    expect_pixel(r, 0, 0, {1.85281819, 2.78310049, 3.7133828});
    expect_pixel(r, 63, 10, {1.85328292, 2.78378536, 3.71428779});
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            ASSERT_EQ(r.mask.at(x, y, 0), 1.0f) << x << "," << y;
}

TEST(AnalyticOracle, GlassSlabMasksPathsThroughTheSides) {
    // A slab narrower than the view: rays near its left/right edges leave through a side face.
    Scene s = glass_slab_emitter();
    std::get<Box>(s.objects[0].shape) = Box{{-0.3, -1, -0.1}, {0.3, 1, 0.1}};
    const Reference r = render(s);
    int masked = 0;
    for (int x = 0; x < 64; ++x)
        masked += r.mask.at(x, 31, 0) == 0.0f ? 1 : 0;
    EXPECT_GT(masked, 0);
    EXPECT_EQ(r.mask.at(32, 31, 0), 1.0f);
}

TEST(AnalyticOracle, BoxFilterWhenTheSceneAntiAliases) {
    Scene s = lambert_directional();
    s.image.samples = 16;
    const Reference r = render(s);
    expect_pixel(r, 10, 10, {0.407436654, 0.190985932, 0.0636619772});
    EXPECT_EQ(r.provenance.samples, 64);
    // Mirror scene: pixels that straddle the mirror's edge are masked, interior ones kept.
    Scene m = mirror_emitter();
    m.image.samples = 4;
    const Reference rm = render(m);
    EXPECT_EQ(rm.mask.at(32, 31, 0), 1.0f);
    int masked = 0;
    for (int x = 0; x < 64; ++x)
        masked += rm.mask.at(x, 31, 0) == 0.0f ? 1 : 0;
    EXPECT_GE(masked, 2); // the left and right mirror edges, and the reflected emitter edge
}

TEST(AnalyticOracle, UnsupportedScenesSayWhy) {
    AnalyticOracle o;
    EXPECT_TRUE(o.unsupported(lambert_point()).empty());
    EXPECT_TRUE(o.unsupported(glass_slab_emitter()).empty());

    Scene sphere = lambert_point();
    sphere.objects[0].shape = Sphere{{0, 0, 0}, 1, 64};
    auto why = o.unsupported(sphere);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("lambert-plane"), std::string::npos);

    // A tilted area light (u x v = (0, -1, 0.5), not parallel to the floor) has no closed form.
    Scene area = lambert_point();
    area.lights[0].shape = AreaLight{{0, 1, 0}, {1, 0, 0}, {0, 0.5, 1}, {1, 1, 1}};
    why = o.unsupported(area);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("not parallel"), std::string::npos) << why[0];
    Scene skew = lambert_point(); // a parallelogram, not a rectangle
    skew.lights[0].shape = AreaLight{{0, 1, 0}, {1, 0, 0.2}, {0, 0, 1}, {1, 1, 1}};
    why = o.unsupported(skew);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("not a rectangle"), std::string::npos) << why[0];

    Scene tex = lambert_point();
    tex.materials[0].texture = TextureRef{"textures/x.png", "textures/x.png", {}};
    why = o.unsupported(tex);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("textured"), std::string::npos);

    Scene rotated = glass_slab_emitter();
    rotated.objects[0].transform.rotate = {0, 10, 0};
    why = o.unsupported(rotated);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("rotated"), std::string::npos);

    Scene lit_emitter = mirror_emitter();
    std::get<Lambert>(lit_emitter.materials[1].model).albedo = {0.5, 0.5, 0.5};
    why = o.unsupported(lit_emitter);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("albedo"), std::string::npos);

    auto fail = o.render(sphere, Quality::ci, {});
    ASSERT_FALSE(fail.has_value());
    EXPECT_NE(fail.error().message.find("closed form"), std::string::npos);
}

// The furnace: E / (1 - rho) on every pixel, exactly (2, 2.5, 4 are floats), and every way the
// recogniser must refuse a box that is not a closed furnace, with its reason.
TEST(AnalyticOracle, FurnaceIsEmissionOverOneMinusAlbedo) {
    const Reference r = render(furnace());
    ASSERT_FALSE(r.image.empty());
    for (int y = 0; y < r.image.height(); ++y)
        for (int x = 0; x < r.image.width(); ++x) {
            EXPECT_EQ(r.image.rgb(x, y), Vec3f(2.0f, 2.5f, 4.0f));
            EXPECT_EQ(r.mask.at(x, y, 0), 1.0f);
        }
    EXPECT_EQ(r.provenance.settings.at("model"), "furnace");
    EXPECT_DOUBLE_EQ(analytic::furnace_radiance_truncated(1.0, 0.5, 2), 1.75);
    EXPECT_DOUBLE_EQ(analytic::furnace_radiance_truncated(3.0, 0.25, 0), 3.0);

    AnalyticOracle o;
    auto reason = [&](const Scene& s) {
        const auto why = o.unsupported(s);
        return why.empty() ? std::string() : why[0];
    };
    EXPECT_EQ(reason(furnace()), "");
    Scene gap = furnace();
    std::get<Quad>(gap.objects[4].shape).u = {1.9, 0, 0}; // narrower than the box's back face
    EXPECT_NE(reason(gap).find("gap"), std::string::npos) << reason(gap);
    Scene outward = furnace();
    std::swap(std::get<Quad>(outward.objects[0].shape).u,
              std::get<Quad>(outward.objects[0].shape).v);
    EXPECT_NE(reason(outward).find("furnace:"), std::string::npos);
    EXPECT_FALSE(reason(outward).empty());
    Scene white = furnace({1.0, 0.4, 0.25});
    EXPECT_NE(reason(white).find("[0, 1)"), std::string::npos) << reason(white);
    Scene outside = furnace();
    outside.camera.position = {0.3, -0.2, 1.4};
    EXPECT_NE(reason(outside).find("not inside"), std::string::npos) << reason(outside);
    Scene near = furnace();
    near.camera.near = 0.5;
    EXPECT_NE(reason(near).find("near"), std::string::npos) << reason(near);
    Scene lit = furnace();
    lit.lights.push_back(make_light(PointLight{{0, 0, 0}, {1, 1, 1}}));
    EXPECT_NE(reason(lit).find("no lights"), std::string::npos) << reason(lit);
    Scene mixed = furnace();
    mixed.materials.push_back(make_material("other", Lambert{{0.5, 0.4, 0.25}}, {1, 1.5, 2.9}));
    mixed.objects[2].material_index = 1;
    EXPECT_NE(reason(mixed).find("same lambert"), std::string::npos) << reason(mixed);
}

// ---- ambient occlusion ---------------------------------------------------------------------

// The AO closed forms against values derived independently of them: the limits named in the
// issue (1/2 at the foot of a wall, 1/4 in a corner), a midpoint-rule quadrature of the corner
// overlap (python3, 2e6 panels, error < 1e-11), Howell's parallel-rectangle factor (an
// independent formula) and the on-axis disk h^2 / (R^2 + h^2).
TEST(AnalyticAo, SegmentQuadrantAndCapLimits) {
    EXPECT_DOUBLE_EQ(analytic::ao_segment(0.0), 0.5); // the foot of an infinite wall
    EXPECT_EQ(analytic::ao_segment(1.0), 0.0);        // the wall just out of reach
    EXPECT_NEAR(analytic::ao_quadrant(0.0, 0.0), 0.25, 1e-15);
    EXPECT_NEAR(analytic::ao_quadrant(0.3, 0.4), 0.070314496404, 1e-10);
    EXPECT_NEAR(analytic::ao_quadrant(0.6, 0.7), 0.001909498257, 1e-10);
    EXPECT_EQ(analytic::ao_quadrant(0.6, 0.8), 0.0); // a^2 + b^2 = 1: the corner out of reach
    // Two infinite walls: 1 - 1/2 - 1/2 + 1/4 = 1/4 unoccluded in the corner.
    EXPECT_NEAR(1 - 2 * analytic::ao_segment(0) + analytic::ao_quadrant(0, 0), 0.25, 1e-15);
    const double R = 0.7, h = 0.4;
    EXPECT_NEAR(1 - analytic::ao_cap(h / std::sqrt(R * R + h * h)), h * h / (R * R + h * h), 1e-15);
}

TEST(AnalyticAo, PolygonFormFactorMatchesHowellTheWallAndTheDisk) {
    const Vec3 p(0, 0, 0), n(0, 1, 0);
    // Parallel square of side 1 centred 0.5 above: Howell B-3 summed over four quarters.
    const Vec3 sq[4] = {{-0.5, 0.5, -0.5}, {0.5, 0.5, -0.5}, {0.5, 0.5, 0.5}, {-0.5, 0.5, 0.5}};
    EXPECT_NEAR(analytic::ao_polygon(p, n, sq, 4), 0.554126423980, 1e-11);
    EXPECT_NEAR(analytic::ao_polygon(p, n, sq, 4),
                analytic::parallel_rectangle_view_factor(-0.5, 0.5, -0.5, 0.5, 0.5), 1e-14);
    // A wall at distance 0.5, 2e6 m wide and 1e6 m tall, from its foot: 1/2 to ~x/H = 5e-7.
    const Vec3 wall[4] = {{-1e6, 0, 0.5}, {1e6, 0, 0.5}, {1e6, 1e6, 0.5}, {-1e6, 1e6, 0.5}};
    EXPECT_NEAR(analytic::ao_polygon(p, n, wall, 4), 0.5, 1e-6);
    // A regular 4096-gon of radius R at height h: the disk's R^2 / (R^2 + h^2) to the polygon's
    // area deficit, (2 pi / 4096)^2 / 6 = 3.9e-7 relative.
    const double R = 0.7, h = 0.4;
    std::vector<Vec3> disk;
    for (int i = 0; i < 4096; ++i) {
        const double a = 2 * std::numbers::pi * i / 4096;
        disk.emplace_back(R * std::cos(a), h, R * std::sin(a));
    }
    EXPECT_NEAR(analytic::ao_polygon(p, n, disk.data(), 4096), R * R / (R * R + h * h), 1e-6);
}

Scene ao_scene(double max_distance) {
    Scene s;
    s.name = "ao-wall";
    s.image = {16, 16, 1};
    s.camera.type = CameraType::orthographic;
    s.camera.position = {0, 3, 1};
    s.camera.look_at = {0, 0, 1};
    s.camera.up = {0, 0, -1};
    s.camera.height = 2;
    s.ambient_occlusion = AmbientOcclusion{max_distance, {}};
    s.materials.push_back(Material{});
    s.materials[0].name = "grey";
    s.materials[0].model = Lambert{Rgb(0.8)};
    s.objects.push_back(Object{});
    s.objects[0].material = "grey";
    s.objects[0].shape = Quad{{0, 0, 2}, {8, 0, 0}, {0, 0, -4}};
    s.objects.push_back(s.objects[0]);
    s.objects[1].shape = Quad{{0, 2, 0}, {8, 0, 0}, {0, 4, 0}};
    return s;
}

// ao-wall.toml's pixels: 1 - segment(x / d) at the pixel centre's distance x from the wall.
TEST(AnalyticAo, WallScenePixelsAreTheSegmentForm) {
    const Reference r = render(ao_scene(1.0));
    ASSERT_FALSE(r.image.empty());
    for (int j = 0; j < 16; ++j) {
        const double x = (j + 0.5) * 2.0 / 16; // top row at the wall (up = -z)
        const double want = 1 - analytic::ao_segment(x);
        EXPECT_NEAR(r.image.rgb(5, j).x, want, 1e-7) << j; // float image
        EXPECT_EQ(r.mask.at(5, j, 0), 1.0f);
    }
    EXPECT_NEAR(r.image.rgb(5, 0).x, 1 - analytic::ao_segment(0.0625), 1e-7);
}

// A scene that asks for AO is never solved as radiance, and a tilted quad is refused.
TEST(AnalyticAo, OnlyAoScenesAndConvexArrangements) {
    Scene s = ao_scene(1.0);
    AnalyticOracle o;
    EXPECT_TRUE(o.unsupported(s).empty());
    Scene lit = s;
    Light key;
    key.shape = PointLight{{0, 1, 1}, Rgb(1.0)};
    lit.lights.push_back(key);
    lit.objects.pop_back(); // one quad and a light: lambert-plane, but AO was asked for
    ASSERT_TRUE(o.render(lit, Quality::ci, {}).has_value());
    EXPECT_EQ(o.render(lit, Quality::ci, {})->provenance.settings.at("model"), "ao-quads");
    Scene behind = s;
    std::get<Quad>(behind.objects[1].shape).position.z = 1.0; // the wall cuts the floor
    const auto why = o.unsupported(behind);
    ASSERT_FALSE(why.empty());
    EXPECT_NE(why[0].find("convex"), std::string::npos) << why[0];
}

} // namespace
} // namespace cl
