#pragma once
/// Textures as the external renderers read them. Neither POV-Ray's image_map nor a Cycles
/// image node can be multiplied by the material's albedo without extra machinery, and both
/// must read a file inside their work folder (POV's I/O restriction, the sandbox), so each
/// adapter writes level 0 of every textured material's texture times its albedo as a linear
/// float EXR into its work folder and maps that file with no colour transform.

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "core/scene/scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace cl {

struct OracleTexture {
    int material = -1; ///< index into Scene::materials
    std::string file;  ///< oracle_texture_file(material)
    Image image;       ///< level 0 x albedo, top-down (an image file's row order)
};

/// "texture-<material>.exr": the name the SDL or the Blender description refers to.
std::string oracle_texture_file(int material);

/// The diffuse albedo a texture multiplies (Lambert, Phong, Blinn-Phong), else 0.
Rgb textured_albedo(const Material& m);

/// One OracleTexture per material with a decoded texture.
std::vector<OracleTexture> premultiplied_textures(const Scene& scene);

/// SHA-256 of the texels (for the cache key: the file names do not say what they hold).
std::string texels_hash(const Image& image);

/// Writes each texture as a float EXR into dir; an I/O failure names the file.
Status write_oracle_textures(const std::vector<OracleTexture>& textures,
                             const std::filesystem::path& dir);

} // namespace cl
