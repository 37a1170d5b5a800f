#pragma once
/// The `radiosity` method: meshing into patches, form factors, four solvers, reconstruction.
/// See radiosity.cpp for the parameter block and conventions; form_factor.h and solver.h for
/// the numerics.
///
/// Form factors: raycast and analytic with Embree visibility (form_factor.h), hemicube with
/// item buffers drawn by core/raster's depth stage (hemicube.h).
///
/// Display: the image is made by casting one camera ray per pixel sample (core/raytrace
/// camera.h, EmbreeScene) and interpolating the vertex radiosities over the hit element
/// (Gouraud in object space: bilinear over parallelogram elements, barycentric over
/// triangles; flat: the element value). This stands in for "through our rasterizer" until
/// core/raster is integrated. With direct = gather (the default) the direct light of every
/// light is added per pixel sample exactly as raytrace computes it, and the interpolated term
/// is only the indirect part R = rho F B' (radiosity.cpp derives the split).

#include "core/scene/method.h"

#include <memory>

namespace cl {

class RadiosityMethod final : public Method {
  public:
    std::string name() const override { return "radiosity"; }
    std::string description() const override;
    std::vector<Knob> knobs() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    std::vector<Pass> passes(const Scene& scene) const override;
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;
};

/// Factory for the method table (reports/suite/registry.cpp).
std::unique_ptr<Method> make_radiosity_method();

} // namespace cl
