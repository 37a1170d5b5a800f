// External renderers as methods (issue 17, reports/suite/external.h): the worked example of
// tools/renderers (POV-Ray through a shell wrapper on the SDL export) compared with the closed
// form like a method, through the reference cache, and a bad renderers file as bad input at its
// file:line:col. Cheap: one 64 x 64 POV-Ray render (no anti-aliasing, well under a second),
// then cache hits.

#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_source = CL_SOURCE_DIR;
const std::string k_example = (k_source / "tools/renderers/renderers.toml").string();

/// lambert-point for `method` against the closed form, without its probes (their 1e-4 is for
/// our float32 methods; the wrapper's POV-Ray writes half floats) and metamorphic relations.
fs::path scene_for(const Scratch& s, const std::string& method) {
    std::string text = slurp(k_source / "scenes/calibration/lambert-point.toml");
    text.resize(text.find("# Metamorphic relations"));
    text = std::regex_replace(text, std::regex(R"(\[\[check\.probe\]\][\s\S]*?\n\n)"), "");
    text.replace(text.find("[check]\n"), 8,
                 "[check]\nmethods = [\"" + method + "\"]\noracles = [\"analytic\"]\n");
    text.replace(text.find("[check.tolerance]\n"), 18,
                 "[check.tolerance]\n\"" + method +
                     ":analytic\" = { metric = \"max_rel\", max = 1e-3, why = \"half-float EXR "
                     "steps are 4.9e-4 relative\" }\n");
    std::ofstream(s / "scene.toml") << text;
    return s / "scene.toml";
}

nlohmann::json cell(const Scratch& s, const std::string& against) {
    const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    for (const auto& c : j["scenes"][0]["comparisons"])
        if (c["against"] == against) return c;
    ADD_FAILURE() << "no comparison against " << against;
    return {};
}

Result validate(const Scratch& s, const std::string& renderers) {
    return s.crosslight("--renderers '" + renderers +
                        "' validate scene.toml --out rep --history h.sqlite --no-progress");
}

} // namespace

TEST(ExternalRenderer, WorkedExampleIsComparedWithTheClosedFormThroughTheCache) {
    Scratch s;
    scene_for(s, "pov-wrapper");
    Result r = validate(s, k_example);
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json c = cell(s, "analytic");
    EXPECT_EQ(c["verdict"], "pass") << c.dump(1);
    EXPECT_EQ(c["kind"], "oracle");
    auto render = [&] {
        return nlohmann::json::parse(slurp(s / "rep/results.json"))["scenes"][0]["renders"][0];
    };
    EXPECT_EQ(render()["method"], "pov-wrapper");
    EXPECT_EQ(render()["settings"]["cache_hit"], "false");
    r = validate(s, k_example);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(render()["settings"]["cache_hit"], "true"); // the oracles' cache, same key
    const Result m = s.crosslight("--renderers '" + k_example + "' methods");
    EXPECT_NE(m.out.find("pov-wrapper: POV-Ray through a shell wrapper"), std::string::npos)
        << m.out;
}

// A renderer whose command fails is an external tool failure: its render is an error, exit 3.
TEST(ExternalRenderer, FailingCommandIsAToolErrorExitThree) {
    Scratch s;
    std::ofstream(s / "r.toml") << "[renderer.broken]\n"
                                   "command = [\"sh\", \"-c\", \"echo no luck >&2; exit 4\", "
                                   "\"{output}\"]\ninput = \"json\"\n";
    scene_for(s, "broken");
    const Result r = validate(s, (s / "r.toml").string());
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_NE(cell(s, "analytic")["reason"].get<std::string>().find("no luck"), std::string::npos)
        << cell(s, "analytic").dump(1);
}

TEST(ExternalRenderer, BadRenderersFileIsBadInputAtItsPosition) {
    struct Case {
        std::string text, at, message;
    };
    const std::string ok = "command = [\"x\", \"{output}\"]\ninput = \"json\"\n";
    for (const Case& c : {
             Case{"[renderer.a]\ncommand = [\"x\"]\ninput = \"json\"\n", "2:11",
                  "command must name its output EXR with {output}"},
             Case{"[renderer.a]\ncommand = []\ninput = \"json\"\n", "2:11",
                  "command must be a non-empty array"},
             Case{"[renderer.a]\ncommand = [\"x\", \"{output}\"]\ninput = \"blend\"\n", "3:9",
                  "input must be \"json\" or \"povray\""},
             Case{"[renderer.a]\n" + ok + "timeout = -1\n", "4:11", "timeout must be seconds"},
             Case{"[renderer.a]\n" + ok + "colour = 1\n", "4:10", "unknown key 'colour'"},
             Case{"[renderer.a]\ninput = \"json\"\n", "1:1", "renderer.a has no command"},
             Case{"[renderer.raytrace]\n" + ok, "1:1",
                  "renderer 'raytrace' has the name of a method"},
             Case{"[renderer.A]\n" + ok, "1:1", "renderer name 'A'"},
             Case{"[other]\n", "1:1", "unknown table 'other'"},
             Case{"[renderer.a]\ncommand = [\"x\"\n", "2:16", "Error while parsing array"},
         }) {
        Scratch s;
        std::ofstream(s / "bad.toml") << c.text;
        const Result r = s.crosslight("--renderers bad.toml methods");
        EXPECT_EQ(r.code, 2) << c.text << r.err;
        EXPECT_EQ(r.err.rfind("bad.toml:" + c.at + ": error: " + c.message, 0), 0u)
            << c.text << "\n"
            << r.err;
        EXPECT_TRUE(r.out.empty()) << r.out;
    }
}
