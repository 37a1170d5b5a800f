#pragma once
/// RGB float textures with a mip chain and OpenGL 4.5 core sampling semantics (spec sections
/// 8.14 "Texture Minification" and 8.15 "Texture Magnification"), so our renderers, the OpenGL
/// oracle and the closed forms all filter the same way.
///
/// Conventions (every user of this header relies on them):
/// - Texel (i, j) of a level of size w x h has its centre at uv ((i + 0.5) / w, (j + 0.5) / h).
/// - uv (0, 0) is the BOTTOM-left corner of the image file (the OBJ / Blender / POV-Ray
///   convention). level(l) therefore stores rows bottom-up: row j = 0 is the row nearest v = 0,
///   i.e. the LAST row of the file. Uploading level(l).data() row by row with glTexImage2D
///   matches, because GL's first row is t = 0.
/// - Mip level l has size max(1, floor(w / 2^l)) x max(1, floor(h / 2^l)) as in GL, down to 1x1;
///   levels() = floor(log2(max(w, h))) + 1.
/// - Reduction filter: each level is built from the one below by a separable box filter over the
///   exact footprint. Texel i of a level of width W' made from width W covers the interval
///   [i r, (i + 1) r) of the finer level, r = W / W'; every finer texel is weighted by the length
///   of its overlap with that interval, divided by r. For even W this is the 2x2 box average;
///   for odd W (e.g. 5 -> 2, r = 2.5: weights 0.4, 0.4, 0.2) it is still exactly area-preserving.
/// - Wrap: repeat = GL_REPEAT (texel index mod size), clamp = GL_CLAMP_TO_EDGE (index clamped to
///   [0, size - 1], so filtering never reads outside the texture and never reads a border).
/// - Non-finite uv, or derivatives that give a NaN LOD, return NaN texels: the caller's image
///   counts them; nothing here hides or repairs them.

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "core/image/texture_modes.h"
#include "core/math/vec.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cl {

/// Largest side of a texture: OpenGL 4.5 guarantees GL_MAX_TEXTURE_SIZE >= 16384 and no more
/// (table 23.53), and the OpenGL oracle must be able to upload every texture a scene names.
constexpr int k_max_texture_side = 16384;
/// Memory a decoded texture may take by default (RGB float with its mip chain, 16 bytes per
/// texel: 4096 x 4096 texels). 256 times the largest texture a scene of the suite uses (256 x
/// 256); the loader, each of our renderers and the OpenGL oracle (a process of its own, plus its
/// GL copy) may hold it at once, about 1 GiB, which a 2-core CI runner (7 GiB) can afford.
constexpr int64_t k_max_texture_bytes = int64_t(256) << 20;

class Texture {
  public:
    Texture() = default; ///< an empty texture (levels() == 0), for containers and later assignment

    /// Reads an image file: 8-/16-bit integer formats are sRGB-decoded (core/image/color.h),
    /// EXR/HDR/float are linear. Grey (1-2 channels) is replicated to RGB; alpha is ignored.
    /// Rows are flipped to bottom-up. The header is checked first: a side over
    /// k_max_texture_side, or more than max_bytes once decoded (decoded_bytes), is refused
    /// before anything is allocated. Fails with an io Diagnostic if the file cannot be opened,
    /// bad_input if it is not an image, does not decode, is too large or holds non-finite
    /// texels. `name` is the texture in messages ("texture 'NAME' is ..."; default: the file's
    /// name).
    static Expected<Texture> load(const std::filesystem::path& file, const std::string& name = {},
                                  int64_t max_bytes = k_max_texture_bytes);
    /// Memory of a w x h texture once decoded: every mip level, RGB float. It is also the peak
    /// load() needs (the decoded file becomes level 0 in place).
    static int64_t decoded_bytes(int w, int h);
    /// level0 is taken as is (rows already bottom-up: row 0 = v near 0); grey is replicated to
    /// RGB and alpha dropped. Builds the mip chain. level0 must not be empty (CHECKed).
    static Texture from_image(Image level0);

    int width() const { return m_levels.empty() ? 0 : m_levels[0].width(); }
    int height() const { return m_levels.empty() ? 0 : m_levels[0].height(); }
    int levels() const { return int(m_levels.size()); }
    /// RGB float, 3 channels, row j = 0 is v near 0.
    const Image& level(int l) const;

    /// Texel (i, j) of level l after wrapping the indices (GL_REPEAT / GL_CLAMP_TO_EDGE).
    Vec3f fetch(int l, int i, int j, TextureWrap w) const;
    /// GL_NEAREST on level l: texel wrap(floor(u * w_l)), wrap(floor(v * h_l)).
    Vec3f sample_nearest(Vec2 uv, int l, TextureWrap w) const;
    /// GL_LINEAR on level l: the 2x2 texels around (u w_l - 1/2, v h_l - 1/2), weights from its
    /// fractional part, indices wrapped.
    Vec3f sample_bilinear(Vec2 uv, int l, TextureWrap w) const;
    /// lambda = log2(rho), GL eq. 8.7-8.9 without bias or clamping:
    /// rho = max(|(du/dx w, dv/dx h)|, |(du/dy w, dv/dy h)|) in level-0 texels per pixel.
    /// -inf for zero derivatives, +inf for infinite ones, NaN if a derivative is NaN.
    double lod(Vec2 duv_dx, Vec2 duv_dy) const;
    /// nearest = GL_NEAREST on level 0 (no mipmaps); bilinear = GL_LINEAR on level 0;
    /// trilinear = min filter GL_LINEAR_MIPMAP_LINEAR with mag filter GL_LINEAR: lambda <= 0 is
    /// magnification (GL_LINEAR on level 0), otherwise lambda is clamped to [0, levels - 1] and
    /// the two neighbouring levels floor(lambda), floor(lambda) + 1 are blended by frac(lambda).
    Vec3f sample(Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, TextureFilter f, TextureWrap w) const;

    /// Number of mip levels for a w x h level 0 (GL: floor(log2(max(w, h))) + 1).
    static int level_count(int w, int h);
    /// Size of one axis at level l (GL: max(1, floor(size / 2^l))).
    static int level_size(int size, int l);

  private:
    std::vector<Image> m_levels;
};

} // namespace cl
