#pragma once
/// External renderers as methods (`--renderers FILE`): a program of the user's, declared in a
/// TOML file, that reads one of the scene's exports and writes an EXR. It runs through the
/// oracles' process runner (its own work folder and process group, a timeout, a log) and their
/// content-addressed cache, and is compared like our methods: a scene lists it by name in
/// [check] methods. On the calibration scenes that makes it checked against the closed forms.
///
///   [renderer.pov-wrapper]
///   description = "POV-Ray through a shell wrapper, reading the SDL export"
///   command = ["sh", "{dir}/povray-wrapper.sh", "{input}", "{output}", "{width}", "{height}"]
///   input = "povray"    # the export it reads: "json" (oracles/common/scene_json) or "povray"
///   timeout = 60        # seconds before its process group is killed
///
/// Placeholders in command: {input} the export's path, {output} the EXR it must write (both
/// in its work folder, its current folder), {width} and {height} the image's size in pixels,
/// {dir} the folder of the renderers file.

#include "core/scene/method.h"
#include "oracles/common/oracle.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace cl {

struct ExternalRendererSpec {
    std::string name, description;
    SourceLoc where;                  ///< the [renderer.NAME] table, for a clash of names
    std::vector<std::string> command; ///< with placeholders
    std::string input;                ///< "json" | "povray"
    double timeout_seconds = 60.0;
    std::filesystem::path dir; ///< the renderers file's folder ({dir})
};

/// Reads a renderers file; anything wrong is bad input at its file:line:col.
Expected<std::vector<ExternalRendererSpec>> load_renderers(const std::filesystem::path& file);

/// The method of one declared renderer, cached and timed out as `config` says.
std::unique_ptr<Method> make_external_method(ExternalRendererSpec spec, const OracleConfig& config);

} // namespace cl
