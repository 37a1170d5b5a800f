#include "reports/suite/registry.h"

#include "core/radiosity/radiosity.h"
#include "core/raster/raster.h"
#include "core/raytrace/ao.h"
#include "core/raytrace/pathtrace.h"
#include "core/raytrace/whitted.h"
#include "oracles/analytic/analytic.h"
#include "oracles/blender/blender.h"
#include "oracles/opengl/opengl.h"
#include "oracles/povray/povray.h"

namespace cl {

Registry make_registry(const OracleConfig& config) {
    Registry r;
    r.config = config;
    // Methods, in the order of ARCHITECTURE.md "Methods and knobs".
    r.methods.push_back(make_raster_method());
    r.methods.push_back(make_raytrace_method());
    r.methods.push_back(make_pathtrace_method());
    r.methods.push_back(make_radiosity_method());
    r.methods.push_back(make_ao_method()); // ambient occlusion: only scenes that ask for it
    // Oracles, most exact first (the default ground truth is the first that runs).
    r.oracles.push_back(make_analytic_oracle());
    r.oracles.push_back(make_povray_oracle(config));
    r.oracles.push_back(make_blender_oracle(BlenderEngine::cycles, config));
    r.oracles.push_back(make_blender_oracle(BlenderEngine::eevee, config));
    r.oracles.push_back(make_blender_oracle(BlenderEngine::workbench, config));
    r.oracles.push_back(make_opengl_oracle(config));
    return r;
}

const Method* Registry::method(const std::string& name) const {
    for (const auto& m : methods)
        if (m->name() == name) return m.get();
    return nullptr;
}

const Oracle* Registry::oracle(const std::string& name) const {
    for (const auto& o : oracles)
        if (o->name() == name) return o.get();
    return nullptr;
}

std::vector<const Method*> Registry::method_list() const {
    std::vector<const Method*> v;
    for (const auto& m : methods)
        v.push_back(m.get());
    return v;
}

std::vector<std::string> Registry::method_names() const {
    std::vector<std::string> v;
    for (const auto& m : methods)
        v.push_back(m->name());
    return v;
}

std::vector<OracleCandidate> Registry::candidates(const Scene& scene) const {
    std::vector<OracleCandidate> v;
    for (const auto& o : oracles)
        v.push_back(oracle_candidate(*o, scene));
    return v;
}

std::vector<std::string> Registry::oracle_names() const {
    std::vector<std::string> v;
    for (const auto& o : oracles)
        v.push_back(o->name());
    return v;
}

} // namespace cl
