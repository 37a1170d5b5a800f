#pragma once
/// FLIP, a perceptual difference evaluator for a test image flipped against a reference, in its
/// LDR form and its HDR form, implemented from the published method:
///
///   [FLIP]    P. Andersson, J. Nilsson, T. Akenine-Moller, M. Oskarsson, K. Astrom,
///             M. D. Fairchild, "FLIP: A Difference Evaluator for Alternating Images",
///             Proc. ACM Comput. Graph. Interact. Tech. 3(2) (High-Performance Graphics 2020).
///   [HDRFLIP] P. Andersson, J. Nilsson, P. Shirley, T. Akenine-Moller, "Visualizing Errors in
///             Rendered High Dynamic Range Images", Eurographics 2021 Short Papers,
///             doi:10.2312/egs.20211015.
///   [RTG2]    P. Andersson, J. Nilsson, T. Akenine-Moller, "Visualizing and Communicating Errors
///             in Rendered Images", Ray Tracing Gems II, ch. 19, 2021 (summary of both).
///
/// Constants were checked against NVIDIA's public reference implementation (NVlabs/flip); the
/// code here is our own, written from the papers. flip.cpp says which step implements what.
///
/// Inputs are linear RGB (our images are linear radiance). Values are expected to be finite:
/// compare_images() counts non-finite pixels and substitutes a finite value before calling these
/// (see metrics.h); called directly with a NaN, the NaN spreads through the filters rather than
/// being hidden. Both results lie in [0, 1]; identical inputs give exactly 0.

#include "core/image/image.h"

#include <vector>

namespace cl {

/// Pixels per degree of visual angle of the papers' default observer: a 0.7 m wide monitor with
/// 3840 pixels seen from 0.7 m, i.e. 3840 px per radian-at-unit-distance = 3840 * pi / 180
/// = 67.02 px/deg. (The brief's "67" rounded this; the exact value keeps our numbers comparable
/// with published FLIP values. The filter radii are the same for 67 and 67.02.)
inline constexpr double flip_default_ppd = 3840.0 * 3.14159265358979323846 / 180.0;

/// Per-pixel LDR-FLIP [FLIP] as a 1-channel image. Linear RGB values are clamped to [0, 1]
/// first, as the reference implementation does for LDR input: this is the error a viewer sees on
/// a display showing the linear values unscaled, highlights clipped (flip_hdr covers those).
/// test and reference must have the same width and height (a CHECK: compare_images validates).
Image flip_ldr(const Image& test, const Image& reference, double ppd = flip_default_ppd);

/// The exposures HDR-FLIP evaluates: count exposures from start to stop (in stops, i.e. the
/// image is scaled by 2^exposure), evenly spaced, both ends included.
struct FlipExposureRange {
    double start = 0.0;
    double stop = 0.0;
    int count = 2;
};

/// [HDRFLIP]: start = log2(x_t / Y_max), stop = log2(x_t / Y_median), where x_t is the
/// input the tone curve maps to t = 0.85 and Y are the reference's luminances;
/// count = max(2, ceil(stop - start)).
/// Our extensions, for inputs the paper does not discuss (both would give an infinite range):
///  - negative luminances count as 0 (FLIP clamps its input to >= 0);
///  - when the median is 0 (over half the reference black, common for an object on a black
///    background) the median of the positive luminances is used instead, so the stop exposure
///    still reveals the darker half of what is lit;
///  - an all-black reference gives start = stop = 0 (two evaluations at exposure 0).
/// The median of n values is the (n/2)-th smallest (0-based), as in the reference code.
FlipExposureRange flip_hdr_exposure_range(std::vector<double> reference_luminance);

/// Per-pixel HDR-FLIP [HDRFLIP]: for each exposure, both images are scaled by 2^exposure,
/// tone-mapped with aces_fitted() and compared with LDR-FLIP; the result is the per-pixel maximum
/// over the exposures. Negative values are clamped to 0 first (tone curves are defined on x >= 0).
Image flip_hdr(const Image& test, const Image& reference, double ppd,
               const FlipExposureRange& exposures);
/// As above with the exposure range taken from all pixels of the reference.
Image flip_hdr(const Image& test, const Image& reference, double ppd = flip_default_ppd);

/// Narkowicz's fit of the ACES filmic curve ("ACES Filmic Tone Mapping Curve", 2016),
/// x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), applied to 0.6 x (the fit expects the input
/// pre-exposed by 0.6; HDR-FLIP folds that in the same way), clamped to [0, 1].
/// Monotone on x >= 0, aces_fitted(0) = 0, saturates at 1 for large x.
double aces_fitted(double x);

} // namespace cl
