#include "core/scene/scene.h"

#include "core/image/texture.h"
#include "core/math/transform.h"

#include <fmt/format.h>

namespace cl {

Mat4 Transform::matrix() const {
    return model_matrix(translate, rotate, scale);
}

Expected<std::shared_ptr<const Texture>> texture_of(const TextureRef& ref) {
    if (ref.data) return ref.data;
    Expected<Texture> t = Texture::load(ref.path, ref.file);
    if (!t) {
        Diagnostic d = t.error();
        if (!d.loc.known()) d.loc = ref.loc;
        return d;
    }
    return std::make_shared<const Texture>(std::move(*t));
}

int Scene::find_material(const std::string& material_name) const {
    for (size_t i = 0; i < materials.size(); ++i)
        if (materials[i].name == material_name) return int(i);
    return -1;
}

int Scene::material_index_of(const Object& o) const {
    if (o.material_index >= 0 && size_t(o.material_index) < materials.size())
        return o.material_index;
    return find_material(o.material);
}

std::string light_label(const Scene& scene, size_t i) {
    const Light& l = scene.lights[i];
    return l.name.empty() ? fmt::format("{}", i) : l.name;
}

} // namespace cl
