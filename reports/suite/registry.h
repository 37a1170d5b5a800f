#pragma once
/// The two explicit tables (CONTRIBUTING.md: one registry table, never static self-registration):
/// every method and every oracle crosslight knows, in the order plans and reports list them.

#include "core/scene/method.h"
#include "core/scene/planner.h"
#include "oracles/common/oracle.h"

#include <memory>
#include <vector>

namespace cl {

struct Registry {
    std::vector<std::unique_ptr<Method>> methods;
    std::vector<std::unique_ptr<Oracle>> oracles; ///< most exact first: analytic leads
    OracleConfig config; ///< how the external oracles run (a study makes an uncached twin)

    const Method* method(const std::string& name) const;
    const Oracle* oracle(const std::string& name) const;
    std::vector<const Method*> method_list() const;
    std::vector<std::string> method_names() const;
    std::vector<std::string> oracle_names() const;
    /// Every oracle as the planner sees it for this scene (name, reasons, whom it checks).
    std::vector<OracleCandidate> candidates(const Scene& scene) const;
};

/// The tables; external oracles run with `config` (cache, refresh, timeout).
Registry make_registry(const OracleConfig& config = {});

} // namespace cl
