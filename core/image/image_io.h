#pragma once
/// Image files through OpenImageIO. EXR is linear float; 8- and 16-bit PNG are sRGB-encoded
/// unless `linear` says otherwise. Writes are atomic: a temporary file in the same folder,
/// renamed over the target only when complete, so a failed write never leaves a partial file.

#include "core/base/diagnostics.h"
#include "core/image/image.h"

#include <cstdint>
#include <map>
#include <string>

namespace cl {

enum class Encoding {
    automatic, ///< from the file: EXR/HDR linear, 8/16-bit integer formats sRGB
    linear,    ///< values are stored as they are
    srgb,      ///< integer formats hold sRGB-encoded values
};

/// The most pixels read_image allocates for one image (its display or its data window): the
/// scene format's largest image side squared, 8192 x 8192, so every image the suite renders or
/// compares fits (1 GiB at 4 float channels). A header asking for more (a 69-byte PNG can claim
/// 65535 x 65535, 64 GiB decoded) is refused before anything is allocated.
constexpr int64_t k_max_read_pixels = int64_t(8192) * 8192;

struct ReadOptions {
    Encoding encoding = Encoding::automatic;
    int64_t max_pixels = k_max_read_pixels; ///< refused above this, from the header alone
    int max_channels = 4;                   ///< channels beyond these are not decoded
};

/// What an image file's header says, read without decoding a pixel.
struct ImageHeader {
    int width = 0, height = 0;           ///< the display window: the size read_image returns
    int data_width = 0, data_height = 0; ///< the data window: the pixels the file stores
    int channels = 0;
};

/// The header of an image file. A file that cannot be opened is an io error with the OS's
/// reason; one that is not an image OpenImageIO can read, or a deep or volume image, is
/// bad_input.
Expected<ImageHeader> read_image_header(const std::string& path);

/// Reads the first subimage. The result has the size of the file's display window with the
/// data window placed in it at its offset; pixels of the display window the data window does
/// not cover are 0, and data outside the display window is dropped (OpenEXR's meaning of the
/// two windows; a crop or overscan render is thus compared where its pixels are). The header
/// is checked against options.max_pixels before anything is allocated. A file that opens but
/// does not decode (truncated, corrupt) is bad_input.
Expected<Image> read_image(const std::string& path, ReadOptions options = {});

struct WriteOptions {
    Encoding encoding = Encoding::automatic;     ///< for PNG: automatic = sRGB-encode
    bool half = false;                           ///< EXR: half instead of float
    std::map<std::string, std::string> metadata; ///< stored as string attributes
};

/// Writes by extension (.exr, .png, .hdr, .tif). PNG output is clipped to [0,1] by the format;
/// NaN is written as 0 there (8-bit has no NaN) - use EXR to keep the values.
Status write_image(const std::string& path, const Image& image, WriteOptions options = {});

} // namespace cl
