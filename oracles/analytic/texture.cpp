#include "oracles/analytic/texture.h"

#include "core/image/image_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace cl::analytic {

Expected<PlaneTexture> PlaneTexture::load(const Scene& scene, const Object& object,
                                          const Material& material) {
    const auto* q = std::get_if<Quad>(&object.shape);
    if (!q || !material.texture) return make_error({}, "textured plane: not a textured quad");
    if (material.filter == TextureFilter::trilinear)
        return make_error({}, fmt::format("textured material '{}': trilinear filtering has no "
                                          "closed form here (mip chain and footprint)",
                                          material.name));
    if (scene.image.samples > 1)
        return make_error({}, "textured plane: image.samples > 1 (texel edges inside a pixel)");
    auto img = read_image(material.texture->path.string());
    if (!img)
        return make_error({}, fmt::format("textured plane: cannot read texture '{}': {}",
                                          material.texture->file, img.error().message));
    PlaneTexture t;
    t.m_image = std::move(*img);
    t.m_nearest = material.filter == TextureFilter::nearest;
    t.m_repeat = material.wrap == TextureWrap::repeat;
    // World-space corner and edges. uv stays attached to the scene's u and v even when a
    // mirroring transform flips the front face (the tessellation keeps per-corner uv too).
    Vec3 c = q->position, u = q->u, v = q->v;
    if (!object.transform.is_identity()) {
        const Mat4 m = object.transform.matrix();
        c = m.point(c);
        u = m.vector(u);
        v = m.vector(v);
    }
    t.m_p0 = c - u * 0.5 - v * 0.5;
    t.m_u = u;
    t.m_v = v;
    return t;
}

Rgb PlaneTexture::texel(long long i, long long j) const {
    const long long w = m_image.width(), h = m_image.height();
    if (m_repeat) {
        i = ((i % w) + w) % w;
        j = ((j % h) + h) % h;
    } else {
        i = std::clamp(i, 0LL, w - 1);
        j = std::clamp(j, 0LL, h - 1);
    }
    const int x = int(i), y = int(h - 1 - j); // row j counts from the bottom of the file
    const int ch = m_image.channels();
    auto c = [&](int k) { return double(m_image.at(x, y, ch < 3 ? 0 : k)); };
    return {c(0), c(1), c(2)};
}

// GL 4.5 section 8.14.2: NEAREST takes texel (floor(s w), floor(t h)); LINEAR the four texels
// around (s w - 1/2, t h - 1/2) with weights from its fractional part; wrap on the indices.
Rgb PlaneTexture::at(const Vec3& p) const {
    const Vec3 n = cross(m_u, m_v), w = p - m_p0;
    const double inv = 1.0 / dot(n, n);
    const double s = dot(cross(w, m_v), n) * inv, t = dot(cross(m_u, w), n) * inv;
    const double x = s * m_image.width(), y = t * m_image.height();
    if (m_nearest) return texel((long long)std::floor(x), (long long)std::floor(y));
    const double fx = std::floor(x - 0.5), fy = std::floor(y - 0.5);
    const double a = x - 0.5 - fx, b = y - 0.5 - fy;
    const auto i = (long long)fx, j = (long long)fy;
    return texel(i, j) * ((1 - a) * (1 - b)) + texel(i + 1, j) * (a * (1 - b)) +
           texel(i, j + 1) * ((1 - a) * b) + texel(i + 1, j + 1) * (a * b);
}

std::string PlaneTexture::formula() const {
    return fmt::format("albedo times the {} texel ({}) of a {}x{} texture at the quad's uv",
                       m_nearest ? "GL_NEAREST" : "GL_LINEAR",
                       m_repeat ? "GL_REPEAT" : "GL_CLAMP_TO_EDGE", m_image.width(),
                       m_image.height());
}

} // namespace cl::analytic
