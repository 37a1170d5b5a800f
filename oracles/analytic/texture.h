#pragma once
/// Textured planes for the analytic oracle: the texel that multiplies a quad's albedo at a
/// point, by the OpenGL 4.5 rules (section 8.14.2) written again here from the spec, on
/// purpose not core/image/texture.h (the oracle must not share the code under test; see
/// CMakeLists.txt). Only level 0 is defined: nearest (GL_NEAREST) and bilinear (GL_LINEAR);
/// trilinear needs a mip chain and a footprint and is not a closed form here (a reason).
///
/// uv of a quad (scenes/FORMAT.md): (0,0) at position - u/2 - v/2, (1,1) at + u/2 + v/2;
/// uv (0,0) is the bottom-left of the image file, so texel row j counts from the file's last
/// row. Texel (i, j) has its centre at ((i + 1/2)/w, (j + 1/2)/h). 8-bit files are
/// sRGB-decoded (core/image/image_io.h read_image), EXR is linear; grey is replicated.

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "core/scene/scene.h"

namespace cl::analytic {

class PlaneTexture {
  public:
    /// The texture of `material` mapped onto quad `object` (its transform applied as the
    /// renderers do). bad_input reasons: not a quad, trilinear filter, image.samples > 1
    /// (a texel edge inside a pixel has no smooth quadrature), an unreadable file.
    static Expected<PlaneTexture> load(const Scene& scene, const Object& object,
                                       const Material& material);
    /// The filtered texel at world point p on the quad's plane.
    Rgb at(const Vec3& p) const;
    /// One line for the oracle's provenance log.
    std::string formula() const;

  private:
    Rgb texel(long long i, long long j) const; ///< with the wrap mode applied
    Image m_image;                             ///< file order (row 0 = top)
    bool m_nearest = false, m_repeat = true;
    Vec3 m_p0, m_u, m_v;
};

} // namespace cl::analytic
