// Textures in the ray tracers: uv of every shape against the tessellation's convention, the
// ray-differential footprint (Igehy 1999) against hand derivations and finite differences,
// and textured renders whose every pixel has a closed form (orthographic camera, so the uv of
// each pixel centre and the footprint are exact).

#include "core/image/image_io.h"
#include "core/raytrace/pathtrace.h"
#include "core/raytrace/texturing.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "core/shading/optics.h"
#include "oracles/analytic/analytic.h"
#include "tests/analytic/calibration_scenes.h"
#include "tests/raytrace/calibration_compare.h"
#include "tests/scratch_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <unistd.h>

namespace cl {
namespace {

namespace fs = std::filesystem;
using namespace cl::testing;

/// A scratch folder for texture files, removed at the end of the test.
struct TempDir : ScratchDir {
    TempDir() : ScratchDir("cl-rt-tex") {}
};

// The 4x4 test texture, texel (i, j) with j = 0 the BOTTOM row (v near 0):
//   R = 1 + i + 4 j (distinct everywhere: a one-texel shift or a row flip changes it by >= 1),
//   G = (i + j) % 2 (a checker), B = i^2 (not affine: box-filtered levels differ from
//   bilinear level 0 between texel centres, which R and G cannot show).
double tex_r(int i, int j) {
    return 1 + i + 4 * j;
}

/// Writes the texture as a linear EXR (file row 0 is the TOP, j = 3).
fs::path write_test_texture(const fs::path& dir) {
    Image file(4, 4, 3);
    for (int y = 0; y < 4; ++y)
        for (int i = 0; i < 4; ++i) {
            const int j = 3 - y;
            file.set_rgb(i, y, Vec3f(float(tex_r(i, j)), float((i + j) % 2), float(i * i)));
        }
    const fs::path p = dir / "grid.exr";
    EXPECT_TRUE(write_image(p.string(), file));
    return p;
}

/// Unit quad in z = 0 (uv (0,0) at (-1/2, -1/2)), lambert albedo (1, 0.5, 0.25), lit by a
/// directional light along -z of irradiance pi: L = albedo texel (1/pi) pi cos 0 = albedo
/// texel. Orthographic camera at z = 1 looking down -z, height 1, W x H pixels: pixel
/// (i, j)'s centre sees x = (i + 1/2)/W - 1/2, y = 1/2 - (j + 1/2)/H, so
/// uv = ((i + 1/2)/W, 1 - (j + 1/2)/H), and one pixel step is du = 1/W, dv = -1/H exactly.
/// shift_u moves the quad by -shift_u along x, i.e. adds shift_u to every pixel's u.
Scene textured_quad(int w, int h, const fs::path& texture, TextureFilter f, TextureWrap wrap,
                    double shift_u = 0) {
    Scene s;
    s.name = "textured-quad";
    s.image = {w, h, 1};
    s.camera.type = CameraType::orthographic;
    s.camera.position = {0, 0, 1};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.height = 1;
    s.lights.push_back(
        make_light(DirectionalLight{{0, 0, -1}, Rgb(std::numbers::pi)}, "sun", false));
    Material m = make_material("grid", Lambert{{1, 0.5, 0.25}});
    m.texture = TextureRef{"grid.exr", texture, {"scene.toml", 7, 11}};
    m.filter = f;
    m.wrap = wrap;
    s.materials.push_back(m);
    s.objects.push_back(make_object(Quad{{-shift_u, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "grid", 0));
    return s;
}

RenderResult render_with(const Method& m, const Scene& s) {
    auto r = m.render(s, {});
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

// Tolerance of a rendered texel value: the image is float (half an ulp, 6e-8 relative), the
// albedo (1/pi) pi product a few double ulps; uv are exact (binary fractions on an axis-aligned
// quad). A one-texel shift changes R by >= 1, a bilinear weight off by 1/4 by >= 0.25.
constexpr double render_rel_tol = 2e-7;

void expect_rgb(const Vec3f& got, double r, double g, double b, const std::string& what) {
    const double want[3] = {r, 0.5 * g, 0.25 * b}; // times the albedo (1, 0.5, 0.25)
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[c], want[c], render_rel_tol * std::abs(want[c]) + 1e-30)
            << what << " channel " << c;
}

TEST(TextureRender, NearestPicksTheTexelUnderEachPixelCentre) {
    // 8x8 pixels over 4x4 texels: pixel (i, j) -> texel (floor(4u), floor(4v)) =
    // (floor((i + 1/2)/2), floor(4 - (j + 1/2)/2)) = (i / 2, 3 - j / 2) (integer division).
    TempDir dir;
    const Scene s = textured_quad(8, 8, write_test_texture(dir.path()), TextureFilter::nearest,
                                  TextureWrap::repeat);
    RaytraceMethod rt;
    const RenderResult r = render_with(rt, s);
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
            const int ti = i / 2, tj = 3 - j / 2;
            expect_rgb(r.image.rgb(i, j), tex_r(ti, tj), (ti + tj) % 2, ti * ti,
                       fmt::format("pixel ({}, {})", i, j));
        }
    EXPECT_EQ(r.counters.at("texture_lookups"), 64.0);
    // The top-left pixel sees the file's top-left texel, R = 1 + 0 + 4 * 3 = 13: a file read
    // without the bottom-up flip would give R = 1.
    EXPECT_NEAR(r.image.rgb(0, 0).x, 13.0, 13.0 * render_rel_tol);
}

TEST(TextureRender, BilinearRepeatAndClampAtTheBorder) {
    // 8x8 pixels: texel-space x = 4u - 1/2 = i/2 - 1/4, y = 4v - 1/2 = 3.25 - j/2.
    // Pixel (1, 0): x = 0.25 -> texels 0, 1 with weights 0.75, 0.25; y = 3.25 -> rows 3 and 4:
    //   repeat: row 4 wraps to row 0, weights 0.75 (row 3), 0.25 (row 0):
    //     R = 0.75 (0.75 * 13 + 0.25 * 14) + 0.25 (0.75 * 1 + 0.25 * 2) = 9.9375 + 0.3125 = 10.25
    //   clamp: row 4 clamps to row 3: R = 0.75 * 13 + 0.25 * 14 = 13.25.
    // Pixel (0, 0): x = -0.25 -> texels -1, 0 with weights 0.25, 0.75:
    //   repeat: column -1 is column 3: R = 0.75 [0.25 * 16 + 0.75 * 13] + 0.25 [0.25 * 4 + 0.75 *
    //   1]
    //         = 0.75 * 13.75 + 0.25 * 1.75 = 10.75
    //   clamp: texel (0, 3) only: R = 13.
    // Pixel (3, 4): x = 1.25, y = 1.25: interior, R is affine in (x, y): 1 + x + 4 y = 7.25.
    //   G: the checker at (1.25, 1.25): weights (0.75, 0.25)^2 on texels (1,1)=0, (2,1)=1,
    //   (1,2)=1, (2,2)=0 -> 2 * 0.75 * 0.25 = 0.375. B: 0.75 * 1^2 + 0.25 * 2^2 = 1.75.
    TempDir dir;
    const fs::path tex = write_test_texture(dir.path());
    RaytraceMethod rt;
    const RenderResult rep =
        render_with(rt, textured_quad(8, 8, tex, TextureFilter::bilinear, TextureWrap::repeat));
    const RenderResult clp =
        render_with(rt, textured_quad(8, 8, tex, TextureFilter::bilinear, TextureWrap::clamp));
    EXPECT_NEAR(rep.image.rgb(1, 0).x, 10.25, 10.25 * render_rel_tol);
    EXPECT_NEAR(clp.image.rgb(1, 0).x, 13.25, 13.25 * render_rel_tol);
    EXPECT_NEAR(rep.image.rgb(0, 0).x, 10.75, 10.75 * render_rel_tol);
    EXPECT_NEAR(clp.image.rgb(0, 0).x, 13.0, 13.0 * render_rel_tol);
    expect_rgb(rep.image.rgb(3, 4), 7.25, 0.375, 1.75, "pixel (3, 4) repeat");
    expect_rgb(clp.image.rgb(3, 4), 7.25, 0.375, 1.75, "pixel (3, 4) clamp");
}

TEST(TextureRender, TrilinearFootprintFromOrthographicDifferentials) {
    // One pixel step is du = 1/W: rho = 4/W texels. W = 8: lambda = -1, W = 4: lambda = 0, both
    // magnification (GL_LINEAR on level 0): bit-identical to the bilinear render.
    TempDir dir;
    const fs::path tex = write_test_texture(dir.path());
    RaytraceMethod rt;
    for (int w : {8, 4}) {
        const RenderResult tri = render_with(
            rt, textured_quad(w, w, tex, TextureFilter::trilinear, TextureWrap::repeat));
        const RenderResult bil =
            render_with(rt, textured_quad(w, w, tex, TextureFilter::bilinear, TextureWrap::repeat));
        EXPECT_EQ(std::memcmp(tri.image.data().data(), bil.image.data().data(),
                              tri.image.data().size() * sizeof(float)),
                  0)
            << w;
    }
    // W = 2: rho = 2, lambda = 1 (to a few double ulps: a level-0 or level-2 weight < 1e-15):
    // level 1 alone (2x2; texel (a, b) = the mean of level-0 block {2a, 2a+1} x {2b, 2b+1}).
    // The quad is shifted so pixel (0, 0) sees uv (3/8, 3/4):
    //   level 1: x = 3/8 * 2 - 1/2 = 1/4, y = 3/4 * 2 - 1/2 = 1 -> texels (0, 1), (1, 1) with
    //   weights 3/4, 1/4. B: level-1 texel a holds (4a^2 + (2a+1)^2)/2 = 0.5 (a = 0), 6.5
    //   (a = 1) -> 0.75 * 0.5 + 0.25 * 6.5 = 2. R is affine, so every level reproduces it:
    //   R = 1 + x0 + 4 y0 at level-0 texel coordinates x0 = 4u - 1/2 = 1, y0 = 4v - 1/2 = 2.5:
    //   12. G: every level >= 1 of a 1-texel checker is 0.5.
    //   level 0 (what bilinear gives): x0 = 1 exactly -> B = 1^2 = 1, not 2.
    const RenderResult r2 = render_with(
        rt, textured_quad(2, 2, tex, TextureFilter::trilinear, TextureWrap::repeat, 0.125));
    expect_rgb(r2.image.rgb(0, 0), 12.0, 0.5, 2.0, "trilinear pixel (0, 0)");
    const RenderResult b2 = render_with(
        rt, textured_quad(2, 2, tex, TextureFilter::bilinear, TextureWrap::repeat, 0.125));
    expect_rgb(b2.image.rgb(0, 0), 12.0, 0.5, 1.0, "bilinear pixel (0, 0)");
}

TEST(TextureRender, PathtraceAgreesWithRaytrace) {
    // One plane cannot see itself: every continuation ray escapes to a black background, so
    // the path tracer's value is the same direct term (deterministic: a delta light).
    TempDir dir;
    const fs::path tex = write_test_texture(dir.path());
    for (TextureFilter f :
         {TextureFilter::nearest, TextureFilter::bilinear, TextureFilter::trilinear}) {
        const Scene s = textured_quad(8, 8, tex, f, TextureWrap::clamp);
        RaytraceMethod rt;
        PathtraceMethod pt;
        const RenderResult a = render_with(rt, s);
        Options o;
        o.values["spp"] = SettingValue{"2", {}};
        auto b = pt.render(s, o);
        ASSERT_TRUE(b.has_value()) << b.error().format();
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i)
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(b->image.rgb(i, j)[c], a.image.rgb(i, j)[c],
                                render_rel_tol * std::abs(a.image.rgb(i, j)[c]));
        EXPECT_EQ(b->counters.at("texture_lookups"), 2 * 64.0);
    }
}

TEST(TextureRender, PassesAndUnsupportedShapes) {
    TempDir dir;
    const fs::path tex = write_test_texture(dir.path());
    Scene s = textured_quad(4, 4, tex, TextureFilter::bilinear, TextureWrap::repeat);
    RaytraceMethod rt;
    PathtraceMethod pt;
    EXPECT_TRUE(rt.unsupported(s).empty());
    EXPECT_TRUE(pt.unsupported(s).empty());
    for (const Method* m : {static_cast<const Method*>(&rt), static_cast<const Method*>(&pt)})
        for (const Pass& p : m->passes(s))
            if (p.name == "texture sampling") {
                EXPECT_TRUE(p.needed);
                EXPECT_EQ(p.reason, "an object uses a textured material");
            }

    Scene csg = s;
    auto a = std::make_shared<CsgNode>();
    a->shape = Sphere{{0, 0, 0}, 0.5, 16};
    auto b = std::make_shared<CsgNode>();
    b->shape = Box{{0, 0, 0}, {1, 1, 1}};
    csg.objects[0].shape = Csg{CsgOp::difference, a, b};
    ASSERT_EQ(rt.unsupported(csg).size(), 1u);
    EXPECT_NE(rt.unsupported(csg)[0].find("CSG"), std::string::npos);

    Scene mesh = s;
    auto tm =
        std::make_shared<TriangleMesh>(tessellate_quad(Quad{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
    tm->uvs.clear();
    mesh.objects[0].shape = Mesh{"flat.obj", "flat.obj", true, tm};
    ASSERT_EQ(pt.unsupported(mesh).size(), 1u);
    EXPECT_NE(pt.unsupported(mesh)[0].find("vt"), std::string::npos);

    Scene mirror = s;
    mirror.materials[0].model = Mirror{{1, 1, 1}};
    ASSERT_EQ(rt.unsupported(mirror).size(), 1u);
    EXPECT_NE(rt.unsupported(mirror)[0].find("albedo"), std::string::npos);

    // A missing file: a Diagnostic at the texture's location in the scene, not a crash.
    Scene missing =
        textured_quad(4, 4, dir.path() / "none.exr", TextureFilter::nearest, TextureWrap::repeat);
    auto r = rt.render(missing, {});
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().loc.line, 7);
    EXPECT_EQ(r.error().loc.col, 11);
    EXPECT_NE(r.error().message.find("grid.exr"), std::string::npos);
}

TEST(TextureRender, TexturedMeshUsesItsVt) {
    // The quad's own tessellation as a mesh (uv (0,0)..(1,1) at its corners): the same image
    // as the analytic quad, to the barycentric rounding of float vertices (exact here: the
    // corners are +-0.5 and the pixel centres binary fractions).
    TempDir dir;
    const fs::path tex = write_test_texture(dir.path());
    Scene quad = textured_quad(8, 8, tex, TextureFilter::bilinear, TextureWrap::repeat);
    Scene mesh = quad;
    auto tm =
        std::make_shared<TriangleMesh>(tessellate_quad(Quad{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
    mesh.objects[0].shape = Mesh{"quad.obj", "quad.obj", false, tm};
    RaytraceMethod rt;
    const RenderResult a = render_with(rt, quad), b = render_with(rt, mesh);
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i)
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(b.image.rgb(i, j)[c], a.image.rgb(i, j)[c],
                            render_rel_tol * std::abs(a.image.rgb(i, j)[c]));
}

TEST(TextureCalibration, FilesHoldForBothTracersAndTheToleranceCanFail) {
    // scenes/calibration/texture-*.toml against the analytic oracle's own GL sampler
    // (oracles/analytic/texture.cpp), for raytrace AND pathtrace (the files test covers
    // raytrace only), with each file's tolerance; then a 1% brighter light must fail it.
    AnalyticOracle oracle;
    RaytraceMethod rt;
    PathtraceMethod pt;
    for (const char* name : {"texture-nearest.toml", "texture-bilinear.toml"}) {
        SCOPED_TRACE(name);
        auto scene = load_scene(fs::path(CL_SOURCE_DIR) / "scenes" / "calibration" / name);
        ASSERT_TRUE(scene.has_value()) << scene.error().format();
        auto truth = oracle.render(*scene, Quality::ci, {});
        ASSERT_TRUE(truth.has_value()) << truth.error().format();
        for (const Method* m : {static_cast<const Method*>(&rt), static_cast<const Method*>(&pt)}) {
            const auto tol = scene->check.tolerances.at(m->name() + ":analytic");
            auto ours = m->render(*scene, {});
            ASSERT_TRUE(ours.has_value()) << ours.error().format();
            const double err = max_rel(ours->image, truth->image, truth->mask);
            EXPECT_LE(err, tol.max) << m->name();
            std::printf("%s %s: max_rel %.3g (tolerance %g)\n", name, m->name().c_str(), err,
                        tol.max);
            auto bright = m->render(brighter(*scene, 1.01), {});
            ASSERT_TRUE(bright.has_value());
            EXPECT_GT(max_rel(bright->image, truth->image, truth->mask), tol.max) << m->name();
        }
        // Trilinear has no closed form in the oracle (mip chain + footprint): a reason.
        Scene tri = *scene;
        tri.materials[0].filter = TextureFilter::trilinear;
        const auto why = oracle.unsupported(tri);
        ASSERT_EQ(why.size(), 1u);
        EXPECT_NE(why[0].find("trilinear"), std::string::npos) << why[0];
    }
}

// ---- uv of the analytic shapes against the tessellation's vertices ------------------------

/// Casts a ray at `target` from outside along -n and returns the surface_uv of the hit.
SurfaceUv uv_at(const EmbreeScene& rt, const Vec3& target, const Vec3& n) {
    const Vec3 o = target + n * 3.0;
    const RtRay ray{Vec3f(o), Vec3f(-n), 0.0f, 10.0f};
    const RtHit h = rt.intersect(ray, false);
    EXPECT_EQ(h.object, 0);
    const SurfaceHit s = rt.surface(o, -n, h);
    SurfaceUv su;
    EXPECT_TRUE(rt.surface_uv(h, s, su));
    return su;
}

TEST(TextureUv, SphereAndBoxMatchTheirTessellation) {
    // Every tessellation vertex lies on the exact surface and carries the uv of the
    // convention: the analytic uv there must agree to float rounding of the vertex position
    // (1e-7 relative; uv moves by at most |dp| / (2 pi r sin theta) per unit of |dp|: we avoid
    // the poles and the seam, where uv is multivalued).
    constexpr double uv_tol = 2e-6; // float position rounding / (2 pi sin 18 deg) x margin
    Scene s;
    s.materials.push_back(make_material("m", Lambert{}));
    const Sphere sphere{{0.3, -0.2, 0.1}, 1.5, 10};
    s.objects.push_back(make_object(sphere, "m", 0));
    auto rt = EmbreeScene::build(s);
    ASSERT_TRUE(rt.has_value());
    const TriangleMesh tm = tessellate_sphere(sphere);
    int checked = 0;
    for (size_t k = 0; k < tm.positions.size(); ++k) {
        const Vec2 want(tm.uvs[k]);
        if (want.y <= 0.0 || want.y >= 1.0 || want.x <= 0.0 || want.x >= 1.0) continue;
        const SurfaceUv su = uv_at(**rt, Vec3(tm.positions[k]), Vec3(tm.normals[k]));
        EXPECT_NEAR(su.uv.x, want.x, uv_tol) << k;
        EXPECT_NEAR(su.uv.y, want.y, uv_tol) << k;
        ++checked;
    }
    EXPECT_GT(checked, 30);

    Scene b;
    b.materials.push_back(make_material("m", Lambert{}));
    const Box box{{-1, -0.5, -0.25}, {1, 0.5, 0.25}};
    b.objects.push_back(make_object(box, "m", 0));
    auto rb = EmbreeScene::build(b);
    ASSERT_TRUE(rb.has_value());
    const TriangleMesh bm = tessellate_box(box);
    for (size_t t = 0; t < bm.triangle_count(); ++t) {
        // An interior point of each triangle, barycentrics (0.2, 0.3, 0.5): uv is affine on a
        // face, so the same weights on the vertex uvs give the exact uv.
        const uint32_t* ix = &bm.indices[3 * t];
        const double w[3] = {0.2, 0.3, 0.5};
        Vec3 p(0.0);
        Vec2 want(0, 0);
        for (int c = 0; c < 3; ++c) {
            p += Vec3(bm.positions[ix[c]]) * w[c];
            want = want + Vec2(bm.uvs[ix[c]]) * w[c];
        }
        const SurfaceUv su = uv_at(**rb, p, Vec3(bm.normals[ix[0]]));
        EXPECT_NEAR(su.uv.x, want.x, 1e-12) << t; // double arithmetic on exact decimals
        EXPECT_NEAR(su.uv.y, want.y, 1e-12) << t;
        // dp/du, dp/dv span the face with e_u x e_v along the outward normal (as tessellated).
        EXPECT_GT(dot(cross(su.dpdu, su.dpdv), Vec3(bm.normals[ix[0]])), 0.0);
    }
}

// ---- ray differentials ---------------------------------------------------------------------

TEST(RayDifferentials, PerspectiveCentreRayClosedForm) {
    // For the centre pixel of an odd image the direction is `forward`, |w| = 1 and w . dw = 0,
    // so dd/dx = dw = right 2 tan(fov/2) aspect / W; a plane at distance D facing the camera
    // gets dp/dx = D dd/dx (do = 0, dt = 0). fov 90, W = H = 5, D = 2: |dp/dx| = 2 * 2/5 = 0.8.
    Scene s;
    s.image = {5, 5, 1};
    s.camera.position = {0, 0, 2};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 90;
    const rt::CameraSetup cam(s);
    const rt::RayDifferential rd = cam.differential(2.5, 2.5);
    const rt::Ray ray = cam.ray(2.5, 2.5);
    SurfaceUv su{{0.5, 0.5}, {4, 0, 0}, {0, 4, 0}}; // a 4 x 4 quad: du = dx / 4
    Vec2 dx, dy;
    rt::uv_derivatives(rd, ray.d, 2.0, {0, 0, 1}, su, dx, dy);
    constexpr double tol = 1e-15; // a handful of double roundings on values ~0.2
    EXPECT_NEAR(dx.x, 0.8 / 4, tol);
    EXPECT_NEAR(dx.y, 0.0, tol);
    EXPECT_NEAR(dy.x, 0.0, tol);
    EXPECT_NEAR(dy.y, -0.8 / 4, tol); // image y grows downward, v upward
}

// A supersampled pixel's footprint is the spacing of its samples, as the rasterizer's and GL's
// derivatives between neighbouring sub-samples: a 4 x 2 grid gives a quarter and a half pixel.
// (Before, every sample kept the whole pixel's footprint and the ray tracer's trilinear texture
// stayed blurred at any sample count: scenes/studies/texture-minification.toml, flat at RMSE
// 0.066-0.072 from 1 to 64 samples.)
TEST(RayDifferentials, FootprintIsTheSpacingOfThePixelsSamples) {
    Scene s;
    s.image = {5, 5, 1};
    s.camera.position = {0, 0, 2};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 90;
    const rt::CameraSetup cam(s);
    const rt::RayDifferential whole = cam.differential(1.3, 3.7);
    const rt::RayDifferential sub = cam.differential(1.3, 3.7, 0.25, 0.5);
    constexpr double tol = 1e-16; // one double rounding of a product, values ~0.4
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(sub.dddx[i], 0.25 * whole.dddx[i], tol);
        EXPECT_NEAR(sub.dddy[i], 0.5 * whole.dddy[i], tol);
    }
}

TEST(RayDifferentials, OffCentreMatchesFiniteDifferencesOnATiltedPlane) {
    // Igehy's first-order differential against the central difference of the true hit points
    // of rays through (px +- h, py): their difference is O(h^2) p''' (smooth here), below 1e-7
    // at h = 1e-3 for this geometry; a differential for the wrong step (e.g. half a pixel) is
    // off by 50%.
    Scene s;
    s.image = {64, 48, 1};
    s.camera.position = {0.3, 1.0, 3.0};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 60;
    const rt::CameraSetup cam(s);
    const Vec3 n = normalize(Vec3(0.2, 1.0, 0.4)), p0(0, -0.1, 0);
    auto hit = [&](double px, double py) {
        const rt::Ray r = cam.ray(px, py);
        const double t = dot(n, p0 - r.o) / dot(n, r.d);
        return std::pair{r.o + r.d * t, t};
    };
    const SurfaceUv su{{0, 0}, {1, 0, 0}, {0, 0, 1}};
    for (auto [px, py] : {std::pair{10.5, 40.5}, {50.25, 30.75}, {32.0, 24.0}}) {
        const auto [p, t] = hit(px, py);
        Vec2 dx, dy;
        rt::uv_derivatives(cam.differential(px, py), cam.ray(px, py).d, t, n, su, dx, dy);
        constexpr double h = 1e-3;
        const Vec3 fdx = (hit(px + h, py).first - hit(px - h, py).first) / (2 * h);
        const Vec3 fdy = (hit(px, py + h).first - hit(px, py - h).first) / (2 * h);
        // (e_x, e_z) are orthonormal: the least-squares solve is du = dp.x, dv = dp.z.
        // Central differences: truncation h^2/6 |p'''| ~ 1e-7 * (3 m * (1/64)^3) ~ 1e-12,
        // rounding 1e-16 * 3 m / h = 3e-13; 1e-9 leaves a wide margin.
        constexpr double tol = 1e-9;
        EXPECT_NEAR(dx.x, fdx.x, tol);
        EXPECT_NEAR(dx.y, fdx.z, tol);
        EXPECT_NEAR(dy.x, fdy.x, tol);
        EXPECT_NEAR(dy.y, fdy.z, tol);
        // Half a pixel step would be off by half of |dp/dx|, far beyond the tolerance.
        EXPECT_GT(0.5 * std::hypot(fdx.x, fdx.z), 1000 * tol);
    }
}

TEST(RayDifferentials, ObliquePlaneStretchesTheFootprint) {
    // Orthographic step s along y onto a plane tilted by theta = 60 deg about x (normal
    // (0, sin t, cos t)): dt = -(do . n)/(d . n) = s tan t, dp = (0, s, -s tan t),
    // |dp| = s / cos t = 2 s. With dp/dv the unit in-plane direction (0, cos t, -sin t) L:
    // dv = 2 s / L.
    const double th = std::numbers::pi / 3, s = 0.01, L = 0.5;
    rt::RayDifferential rd;
    rd.valid = true;
    rd.dodx = {s, 0, 0};
    rd.dody = {0, s, 0};
    const Vec3 n(0, std::sin(th), std::cos(th));
    const SurfaceUv su{{0, 0}, {L, 0, 0}, Vec3(0, std::cos(th), -std::sin(th)) * L};
    Vec2 dx, dy;
    rt::uv_derivatives(rd, {0, 0, -1}, 1.7, n, su, dx, dy);
    EXPECT_NEAR(dx.x, s / L, 1e-15);
    EXPECT_NEAR(dy.y, 2 * s / L, 1e-14); // tan and cos of pi/3 to a few ulps
    // Grazing (d . n = 0): an unbounded footprint, infinite, never NaN.
    rt::uv_derivatives(rd, {0, 0, -1}, 1.7, {0, 1, 0}, su, dx, dy);
    EXPECT_TRUE(std::isinf(dx.x) && std::isinf(dy.y));
    // No differential (pathtrace after a diffuse bounce): zero, i.e. magnification.
    rt::uv_derivatives(rt::RayDifferential{}, {0, 0, -1}, 1.7, n, su, dx, dy);
    EXPECT_EQ(dx.x, 0.0);
    EXPECT_EQ(dy.y, 0.0);
}

TEST(RayDifferentials, RefractionMatchesFiniteDifferences) {
    // Refract the directions d(x +- h) of a fan of rays through a flat interface (eta 1.5)
    // and difference them: Igehy's dt = mu dd + (mu - mu^2 c / cos_t) dc n must agree to
    // O(h^2) (1e-8 at h = 1e-4 for this smooth map). The reflection differential likewise.
    const Vec3 n(0, 0, 1); // incident side: d . n < 0
    const double eta = 1.5;
    auto dir = [](double x) { return normalize(Vec3(0.3 + x, -0.2 + 0.5 * x, -1.0)); };
    rt::RayDifferential rd;
    rd.valid = true;
    constexpr double h = 1e-4;
    rd.dddx = (dir(h) - dir(-h)) / (2 * h);
    rd.dddy = Vec3(0.0);
    const Vec3 d = dir(0);
    Vec3 t0, tp, tm;
    ASSERT_TRUE(refract(d, n, eta, t0));
    ASSERT_TRUE(refract(dir(h), n, eta, tp));
    ASSERT_TRUE(refract(dir(-h), n, eta, tm));
    const rt::RayDifferential out = rt::refracted_differential(rd, d, 1.0, n, eta, t0);
    const Vec3 fd = (tp - tm) / (2 * h);
    constexpr double tol = 1e-7; // O(h^2) of both central differences, with margin
    EXPECT_NEAR(out.dddx.x, fd.x, tol);
    EXPECT_NEAR(out.dddx.y, fd.y, tol);
    EXPECT_NEAR(out.dddx.z, fd.z, tol);
    const rt::RayDifferential refl = rt::reflected_differential(rd, d, 1.0, n);
    const Vec3 fr = (reflect(dir(h), n) - reflect(dir(-h), n)) / (2 * h);
    EXPECT_NEAR(refl.dddx.x, fr.x, tol);
    EXPECT_NEAR(refl.dddx.z, fr.z, tol);
    // A wrong formula (no normal term: dt = mu dd) is caught: it misses the z component.
    EXPECT_GT(std::abs(rd.dddx.z / eta - fd.z), 10 * tol);
}

} // namespace
} // namespace cl
