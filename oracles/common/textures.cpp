#include "oracles/common/textures.h"

#include "core/base/hash.h"
#include "core/base/overloaded.h"
#include "core/image/image_io.h"
#include "core/image/texture.h"

#include <fmt/format.h>

namespace cl {

std::string oracle_texture_file(int material) {
    return fmt::format("texture-{}.exr", material);
}

Rgb textured_albedo(const Material& m) {
    return std::visit(Overloaded{
                          [](const Lambert& l) { return l.albedo; },
                          [](const Phong& p) { return p.albedo; },
                          [](const BlinnPhong& p) { return p.albedo; },
                          [](const auto&) { return Rgb(0.0); },
                      },
                      m.model);
}

std::vector<OracleTexture> premultiplied_textures(const Scene& scene) {
    std::vector<OracleTexture> out;
    for (size_t mi = 0; mi < scene.materials.size(); ++mi) {
        const Material& m = scene.materials[mi];
        if (!m.texture || !m.texture->data) continue;
        const Rgb albedo = textured_albedo(m);
        const Image& level0 = m.texture->data->level(0);
        const int w = level0.width(), h = level0.height();
        Image file(w, h, 3);
        // Level 0 is bottom-up (row 0 at v = 0); an image file is top-down.
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i)
                for (int c = 0; c < 3; ++c)
                    file.at(i, h - 1 - j, c) = float(level0.at(i, j, c) * albedo[c]);
        out.push_back({int(mi), oracle_texture_file(int(mi)), std::move(file)});
    }
    return out;
}

std::string texels_hash(const Image& image) {
    const std::vector<float>& px = image.data();
    return sha256_hex(
        std::string(reinterpret_cast<const char*>(px.data()), px.size() * sizeof(float)));
}

Status write_oracle_textures(const std::vector<OracleTexture>& textures,
                             const std::filesystem::path& dir) {
    for (const OracleTexture& t : textures) {
        WriteOptions float_exr; // the renderer reads the texels at the precision written
        if (Status st = write_image((dir / t.file).string(), t.image, float_exr); !st) return st;
    }
    return Ok{};
}

} // namespace cl
