#pragma once
/// Image comparison metrics (ARCHITECTURE.md "Comparison and statistics"): pixelwise errors, PSNR, SSIM, FLIP (LDR and
/// HDR) and the fraction of pixels over a threshold, each with a per-pixel map for the report;
/// the global gain between the images and the error left after removing it, reported apart from
/// the raw errors (alignment is reported, never applied silently).
///
/// Definitions. a = test, b = reference; sums run over the R, G, B values of the compared pixels
/// (N pixels, 3N values; a 1-channel image is grey, its value used for R, G and B; alpha and any
/// fourth channel are ignored); f = rel_floor:
///   max_abs       = max |a - b|
///   mean_abs      = sum |a - b| / 3N
///   rmse          = sqrt(MSE),  MSE = sum (a - b)^2 / 3N
///   max_rel       = max |a - b| / max(|b|, f)
///   mean_rel      = sum |a - b| / max(|b|, f) / 3N
///   rel_mse       = sum (a - b)^2 / (b^2 + f^2) / 3N
///   psnr          = 10 log10(peak^2 / MSE) dB; +inf when MSE = 0 (kept as +inf: a JSON writer must
///                   write it as a string or null, never as a made-up large number)
///   fraction_over = (pixels whose largest channel relative error |a - b| / max(|b|, f) is
///                   > threshold) / N
///   ssim          = mean SSIM map (see compare_images)
///   flip_ldr, flip_hdr = mean FLIP maps (flip.h)
///   nonfinite_pixels = pixels with a NaN or Inf in R, G or B of either image (not compared)
/// Relative metrics are asymmetric on purpose: the reference is the denominator. rmse, max_abs,
/// mean_abs, ssim and flip_ldr are symmetric in (test, reference); flip_hdr is not (its exposures
/// come from the reference), nor is psnr when its peak comes from the reference.
///
/// Pixels compared: those the mask selects whose R, G, B are finite in both images. A pixel with
/// a non-finite value is counted (nan_test, ... and nonfinite_pixels) and excluded from every
/// mean and max; it is never repaired into a number that looks like a result. Counts are over
/// the pixels the mask selects (Image::nan_count() counts the whole image).

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "reports/metrics/flip.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace cl {

struct CompareOptions {
    /// 1-channel, same width and height as the images; compare where mask > 0.5. Empty = all.
    Image mask;
    /// Denominator floor of the relative metrics. Our images are linear radiance calibrated so
    /// that 1.0 is display white; below 1% of white (sRGB code value ~25 of 255) a relative error
    /// stops meaning anything (a black pixel would turn any absolute error into an infinite
    /// relative one), so there the relative metrics become absolute error / 0.01. Note rel_mse
    /// adds f^2 = 1e-4 under the square, not the 0.01 of the denoising literature's relMSE
    /// (Rousselle et al. 2011), which would be f = 0.1.
    double rel_floor = 0.01;
    /// fraction_over counts pixels whose relative error exceeds this (1%).
    double threshold = 0.01;
    /// PSNR peak; <= 0 means the largest R, G, B value of the reference's compared pixels.
    double peak = 1.0;
    /// Fill Comparison::maps (the metrics are computed either way).
    bool maps = true;
    /// FLIP viewing condition, pixels per degree (flip.h: the papers' default observer).
    double flip_ppd = flip_default_ppd;
};

struct Comparison {
    /// metric_names() -> value. Means and maxima are NaN when no pixel could be compared (every
    /// selected pixel non-finite): a verdict must treat NaN as a failure.
    std::map<std::string, double> metrics;
    /// Per-pixel maps, 1-channel, same size as the images: "abs", "rel", "sq" (per-pixel mean over
    /// R, G, B of |a-b|, of the relative error and of (a-b)^2, so each map's mean is mean_abs,
    /// mean_rel, MSE; a map's maximum can be below max_abs / max_rel, which take the largest
    /// channel), "over" (1 where fraction_over counts the pixel, else 0), "ssim", "flip_ldr",
    /// "flip_hdr". Pixels the mask leaves out hold the "no difference" value (0; 1 in "ssim");
    /// pixels with a non-finite value hold NaN, so the report shows them (heatmap() flags NaN).
    std::map<std::string, Image> maps;
    /// Least-squares scale s minimising sum (s a - b)^2 over the compared values:
    /// s = sum a b / sum a^2. NaN when the test is black on every compared pixel (any s fits).
    double gain = 1.0;
    /// The pixelwise metrics (max_abs, mean_abs, rmse, max_rel, mean_rel, rel_mse, psnr,
    /// fraction_over) of gain * test against the reference: the structural error left once the
    /// global scale is removed. With gain NaN they are computed with s = 1 (the test is black,
    /// every s gives the same error).
    std::map<std::string, double> after_gain;
    int64_t nan_test = 0;      ///< selected pixels with a NaN in R, G or B of the test
    int64_t nan_reference = 0; ///< ... of the reference
    int64_t inf_test = 0;      ///< selected pixels with a +-Inf (a pixel can count as NaN and Inf)
    int64_t inf_reference = 0;
    int64_t compared_pixels = 0;          ///< N: selected pixels finite in both images
    double psnr_peak = 1.0;               ///< the peak psnr used
    FlipExposureRange flip_hdr_exposures; ///< the exposures flip_hdr evaluated
};

/// Compares test against reference. Errors (bad_input): an empty image; width, height or channel
/// count that differ (RGB against RGBA is accepted: alpha is ignored), naming both shapes; a mask
/// of the wrong shape or selecting no pixel; a non-positive or non-finite rel_floor, flip_ppd or
/// threshold (threshold may be 0).
///
/// SSIM (Wang, Bovik, Sheikh, Simoncelli, "Image Quality Assessment: From Error Visibility to
/// Structural Similarity", IEEE TIP 13(4), 2004): 11x11 Gaussian window, sigma 1.5, K1 = 0.01,
/// K2 = 0.03, on luminance. Dynamic range: both images' luminance Y goes through the same fixed
/// display transform, v = srgb_encode(aces_fitted(Y)) in [0, 1], and L = 1. Why: SSIM's constants
/// C1 = (K1 L)^2, C2 = (K2 L)^2 assume a display-referred signal of known range (it was designed
/// and validated on 8-bit gamma-encoded images); a fixed curve keeps SSIM symmetric in
/// (test, reference) and independent of which image is called the reference, where L from the
/// reference maximum would not be, and one bright emitter in view would make C1 and C2 so large
/// that SSIM stopped seeing the rest of the image. Highlights are compressed, not clipped, so
/// errors there still count. Window statistics use only compared pixels (normalised convolution:
/// weights renormalised over the compared pixels in the window, which also handles the border).
Expected<Comparison> compare_images(const Image& test, const Image& reference,
                                    const CompareOptions& options = {});

/// True for metrics where larger is better (psnr, ssim); false for the error metrics.
bool higher_is_better(const std::string& metric);

/// The metric names, the contract with the scene file: max_abs, max_rel, mean_abs, mean_rel,
/// rmse, rel_mse, psnr, ssim, flip_ldr, flip_hdr, fraction_over, nonfinite_pixels.
std::vector<std::string> metric_names();

/// RGB visualisation of a 1-channel map (channel 0 of a wider one) with the magma colormap
/// (van der Walt and Smith, matplotlib, CC0; 17 of its 256 entries, linearly interpolated in
/// its sRGB-encoded values): 0 -> black-purple, vmax -> pale yellow, values clamped to
/// [0, vmax]. vmax <= 0 or non-finite: the map's largest finite value (1 if that is 0).
/// NaN pixels are pure green, a colour magma never takes. The result holds linear values, so
/// write_image() to PNG reproduces magma's display colours.
Image heatmap(const Image& map, double vmax);

/// |test - reference| per R, G, B (3 channels, linear, NaN and Inf kept as they come out).
/// Empty when width or height differ (compare_images reports that as a diagnostic).
Image difference_image(const Image& test, const Image& reference);

} // namespace cl
