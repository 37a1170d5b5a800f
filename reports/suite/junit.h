#pragma once
/// JUnit XML for CI dashboards: one testsuite per scene, one testcase per comparison or probe.
/// fail -> <failure>, error -> <error>, n.a. -> <skipped> with its reason, warn -> passes with
/// the reason in <system-out> (a warning must be visible without failing the build).

#include "reports/suite/results.h"

#include <string>

namespace cl {

std::string render_junit(const RunRecord& run);
/// XML text escaping (&, <, >, ", ') and removal of characters XML 1.0 cannot carry.
std::string xml_escape(const std::string& s);

} // namespace cl
