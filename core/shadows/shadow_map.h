#pragma once
/// Shadow maps: depth texels per light face, written by the raster method's depth-only pass
/// (or, in tests, filled analytically), and the shadow lookup with four bias models and four
/// filters. Every model is one small function below with its formula and source.
///
/// Parameters (raster knobs, ARCHITECTURE.md "Methods and knobs"; names are the CLI contract):
///   map_size  int     2048   texels per face side (size x size per face, 6 faces for points)
///   bias      enum    slope  constant | slope | normal | receiver        (BiasModel)
///   pcf       int     1      filter width in texels; 1 = no filtering    (FilterSettings.width)
///   soft      enum    off    off | pcss (needs an area light)           (FilterKind::pcss)

#include "core/shadows/light_space.h"

#include <cstdint>
#include <limits>
#include <vector>

namespace cl::shadows {

/// How a texel's depth is held. linear_float is crosslight's default: float of the linear
/// light depth, relative precision 2^-24 at every depth (SM-6). The others model what a GPU
/// depth buffer holds, decoded back to linear depth on read, so their precision is real.
enum class DepthStorage {
    linear_float,     ///< float(linear depth)
    standard_float,   ///< float window depth (z_ndc + 1) / 2, GL standard
    reversed_float,   ///< float reversed window depth 1 - (z_ndc + 1) / 2, computed directly
    standard_unorm16, ///< 16-bit fixed point standard window depth
    standard_unorm24, ///< 24-bit fixed point standard window depth
};

/// Window depth in [0, 1] of a linear light depth for a face's projection (GL standard).
/// Perspective: f (d - n) / ((f - n) d); orthographic: (d - n) / (f - n).
double standard_window_depth(const LightFace& face, double linear_depth);
/// Reversed: 1 - standard, computed without the cancellation: n (f - d) / ((f - n) d).
double reversed_window_depth(const LightFace& face, double linear_depth);
/// Inverses of the two.
double linear_from_standard(const LightFace& face, double window_depth);
double linear_from_reversed(const LightFace& face, double window_depth);

class ShadowMap {
  public:
    ShadowMap(LightView view, int size, DepthStorage storage = DepthStorage::linear_float);

    int size() const { return m_size; }
    int face_count() const { return int(m_view.faces.size()); }
    const LightView& view() const { return m_view; }
    const LightFace& face(int i) const { return m_view.faces[size_t(i)]; }
    DepthStorage storage() const { return m_storage; }

    /// Every texel empty: no occluder, lit for every receiver.
    void clear();
    /// Writes the linear light depth of the nearest surface at texel (x, y) of `face`,
    /// rounded to the storage format. +inf empties the texel.
    void store(int face, int x, int y, double linear_depth);
    /// Writes a window depth as the rasterizer's depth buffer holds it (standard or reversed
    /// per the storage; for linear_float storage it is decoded to linear first).
    void store_window(int face, int x, int y, double window_depth, bool reversed);
    /// The stored depth decoded to linear light depth; +inf for an empty texel.
    double depth(int face, int x, int y) const;

  private:
    float encode(const LightFace& f, double linear_depth) const;
    double decode(const LightFace& f, float stored) const;

    LightView m_view;
    int m_size;
    DepthStorage m_storage;
    float m_clear;
    std::vector<float> m_texels; ///< face-major, then row-major (row 0 = top)
};

/// Reference depth pass: for every texel centre of every face, the nearest hit of the texel's
/// ray with the triangles (Moller-Trumbore in double), stored as linear light depth; empty
/// where nothing is hit. O(texels x triangles), parallel over rows (each texel independent, so
/// the result does not depend on the thread count). For small scenes and tests: the raster
/// method's depth-only pass must agree with it to within its own depth precision.
void fill_by_ray_casting(ShadowMap& map, const std::vector<TriangleMesh>& meshes);

// ---- bias models --------------------------------------------------------------------------

enum class BiasModel { constant, slope, normal, receiver };

struct BiasSettings {
    BiasModel model = BiasModel::slope;
    /// Constant depth bias, metres of light depth (every model adds it; for `receiver` it is
    /// the tiny constant that covers float rounding only).
    double constant = 0.0;
    /// Slope scale: bias += slope_scale * max depth slope per texel (D3D SlopeScaledDepthBias).
    double slope_scale = 1.0;
    /// Upper limit of constant + slope term (D3D DepthBiasClamp).
    double slope_clamp = std::numeric_limits<double>::infinity();
    /// Normal offset, texels: the lookup point moves this many texel widths along the normal.
    double normal_texels = 1.0;
};

/// Depth of the receiver plane (through p, normal n) along the ray of continuous texel
/// position `texel` of `face`, in that face's linear depth. Falls back to p's own depth when
/// the ray is parallel to the plane or meets it behind the eye. Exact ray/plane intersection
/// rather than Isidoro's linearised ddx/ddy Jacobian: the same plane, no derivative error.
double receiver_plane_depth(const LightFace& face, int size, const Vec3& p, const Vec3& n,
                            const Vec2& texel);

/// Max depth slope per texel of the receiver plane at p: max(|dz/dx|, |dz/dy|) over one texel,
/// as D3D defines MaxDepthSlope; for an axis-aligned tilt θ in ortho it is s tan θ (SM-1).
double max_depth_slope(const LightFace& face, int size, const Vec3& p, const Vec3& n);

/// Slope-scaled bias, D3D11 "Depth Bias" (float formula):
///   bias = min(DepthBiasClamp, DepthBias + SlopeScaledDepthBias * MaxDepthSlope).
double slope_scaled_bias(const BiasSettings& b, double max_slope);

/// Normal offset (Holbert, "Normal Offset Shadows", GDC 2011): look up p + n * k * texel size
/// at p's depth, so the offset grows with the texel footprint instead of the depth slope.
Vec3 normal_offset_point(const BiasSettings& b, const LightFace& face, int size, const Vec3& p,
                         const Vec3& n);

// ---- filters ------------------------------------------------------------------------------

enum class FilterKind {
    nearest,  ///< one texel, the one containing the point
    pcf,      ///< box of width x width texels, each texel weighted by its overlap (width 1 =
              ///< bilinear PCF); a straight edge gives exactly clamp(0.5 + x / (width s))
    pcf_taps, ///< width x width point taps one texel apart, nearest each (the classic staircase)
    poisson,  ///< poisson_taps point taps in a disk of diameter `width` texels, nearest each
    pcss,     ///< Fernando 2005: blocker search, penumbra estimate, then `pcf` of that width
};

struct FilterSettings {
    FilterKind kind = FilterKind::nearest;
    double width = 1.0;    ///< texels (pcf, pcf_taps, poisson)
    int poisson_taps = 16; ///< 1..64
    /// PCSS: light width, metres (a disk's diameter; for an orthographic face the tangent of the
    /// light's angular diameter).
    double light_width = 0.0;
    double max_width = 64.0;        ///< PCSS: clamp of the filter width, texels (SM-5 stiff case)
    double max_search_width = 64.0; ///< PCSS: clamp of the blocker-search width, texels
};

/// PCSS penumbra width on the receiver, similar triangles (Fernando 2005; SM-5):
/// w = (d_receiver - d_blocker) * w_light / d_blocker. +inf when d_blocker <= 0.
double pcss_penumbra_width(double receiver_depth, double blocker_depth, double light_width);

/// A deterministic Poisson-disk pattern of `count` points in the unit disk (dart throwing with
/// a fixed PCG32 stream; minimum distance 0.75 / sqrt(count), shrunk until it fits).
const std::vector<Vec2>& poisson_disk(int count);

struct ShadowSample {
    double visibility = 1.0; ///< 1 lit, 0 shadowed
    LookupStatus status = LookupStatus::inside;
    int face = 0;
    double filter_width = 1;  ///< texels actually used (PCSS: the estimate, after clamping)
    double blocker_depth = 0; ///< PCSS: average blocker depth; 0 when no blocker was found
};

/// Visibility of world point p (unit normal n, facing the light side) from the map's light.
/// Outside the frustum and behind the light: lit (SM-7). Taps beyond a single face's edge are
/// lit (border 1.0); on a cube map they continue on the neighbouring face.
ShadowSample shadow_visibility(const ShadowMap& map, const Vec3& p, const Vec3& n,
                               const BiasSettings& bias, const FilterSettings& filter);

} // namespace cl::shadows
