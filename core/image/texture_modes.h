#pragma once
/// How a texture is filtered and wrapped: the scene's words for them and the sampler's, one type
/// each (core/image/texture.h samples with them, core/scene/scene.h stores them per material).

namespace cl {

/// GL_NEAREST, GL_LINEAR, GL_LINEAR_MIPMAP_LINEAR.
enum class TextureFilter { nearest, bilinear, trilinear };
/// GL_REPEAT, GL_CLAMP_TO_EDGE.
enum class TextureWrap { repeat, clamp };

} // namespace cl
