// cl_wide_report OUT.html: a report whose calibration section is as wide as a full run's (every
// oracle and method of the suite: 21 comparison pairs and 4 sets of probes, with the plan's
// long n.a. reasons), through
// the product's render_html, so the browser test can check that it fits 1400 px without
// rendering POV-Ray and Blender in CI.

#include "reports/suite/html.h"
#include "reports/suite/outputs.h"

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

using namespace cl;

ComparisonRecord calibration_cell(const std::string& method, const std::string& against,
                                  const std::string& kind, const std::string& metric,
                                  double value) {
    ComparisonRecord c;
    c.method = method;
    c.against = against;
    c.kind = kind;
    c.metric = metric;
    c.value = value;
    c.limit = 4.0;
    c.verdict = Verdict::pass;
    c.wall_seconds = 12.345;
    return c;
}

/// The plan's reasons a full run gives for what does not run on a calibration scene (the
/// texts of BlenderOracle and RadiosityMethod::unsupported), long unbreakable tokens included.
const std::map<std::string, std::map<std::string, std::string>>& skipped_reasons() {
    static const std::map<std::string, std::map<std::string, std::string>> reasons{
        {"blinn-phong-highlight",
         {{"cycles", "material 'floor': only Lambert, mirror and glass have exact Blender "
                     "equivalents (oracles/CONVENTIONS.md 'Blender materials': Phong-like and "
                     "microfacet lobes differ)"},
          {"radiosity", "material 'floor' is not lambert: radiosity patches are Lambertian (no "
                        "specular or view-dependent reflection)"}}},
        {"texture-bilinear",
         {{"cycles", "material 'floor': textures are not translated yet"},
          {"eevee", "material 'floor': textures are not translated yet"},
          {"radiosity", "material 'floor' is textured ('textures/texture-grid.png'): a radiosity "
                        "patch carries one albedo, texture lookup is not written"}}}};
    return reasons;
}

SceneRecord scene(const std::string& name) {
    SceneRecord s;
    s.name = name;
    s.topic = "calibration";
    s.file = "scenes/calibration/" + name + ".toml";
    const auto skip = skipped_reasons().find(name);
    if (skip != skipped_reasons().end()) s.skipped = skip->second;
    auto runs = [&](const std::string& who) { return !s.skipped.count(who); };
    for (const char* o : {"cycles", "eevee", "povray", "opengl"})
        if (runs(o))
            s.comparisons.push_back(
                calibration_cell(o, "analytic", "calibration", "fdr_fraction", 0.012345));
    for (const char* m : {"raytrace", "pathtrace", "raster", "radiosity"})
        if (runs(m))
            s.comparisons.push_back(calibration_cell(m, "analytic", "oracle", "max_rel", 6.25e-08));
    // Every method-against-oracle pair the plans of scenes/calibration make (crosslight plan).
    for (const char* m : {"raytrace", "pathtrace", "raster", "radiosity"})
        for (const char* o : {"povray", "cycles", "eevee", "opengl"})
            if (runs(m) && runs(o) && (std::string(o) != "opengl" || std::string(m) == "raster"))
                s.comparisons.push_back(calibration_cell(m, o, "oracle", "bias_z", 1.2345));
    for (const char* m : {"raytrace", "pathtrace", "raster"}) {
        ProbeRecord p;
        p.method = m;
        p.pass = true;
        p.worst_rel = 1.234e-7;
        s.probes.push_back(p);
    }
    return s;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: cl_wide_report OUT.html\n");
        return 2;
    }
    RunRecord run;
    run.started = run.finished = "2026-01-01T00:00:00Z";
    run.quality = "ci";
    run.host = "wide-report";
    for (const char* name :
         {"area-light", "blinn-phong-highlight", "glass-slab-emitter", "texture-bilinear"})
        run.scenes.push_back(scene(name));
    if (Status s = write_text_atomic(argv[1], render_html(run, {})); !s) {
        print_error(s.error().format());
        return 2;
    }
    return 0;
}
