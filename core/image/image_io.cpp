#include "core/image/image_io.h"

#include "core/base/file_io.h"
#include "core/image/color.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <memory>
#include <string_view>
#include <tuple>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;

namespace {

bool is_float_format(OIIO::TypeDesc t) {
    return t.basetype == OIIO::TypeDesc::FLOAT || t.basetype == OIIO::TypeDesc::HALF ||
           t.basetype == OIIO::TypeDesc::DOUBLE;
}

std::string lower_extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    std::transform(e.begin(), e.end(), e.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

/// Walks one EXR header (attributes: name\0 type\0 int32 size, value; a lone \0 ends it) and
/// returns its attribute count, or the reason the header does not fit in the file.
Expected<int> walk_exr_header(std::ifstream& in, const std::string& path, int64_t file_size) {
    for (int count = 0;; ++count) {
        std::string name, type;
        std::getline(in, name, '\0');
        if (in && name.empty()) return count;
        std::getline(in, type, '\0');
        unsigned char b[4] = {};
        in.read(reinterpret_cast<char*>(b), 4);
        if (!in) return io_error(path, "corrupt EXR header: it ends before its last attribute");
        const int64_t size = int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 |
                                     uint32_t(b[3]) << 24);
        const int64_t left = file_size - int64_t(in.tellg());
        if (size < 0 || size > left)
            return io_error(path, fmt::format("corrupt EXR header: an attribute of {} bytes, but "
                                              "the file has only {} bytes left",
                                              size, left));
        in.seekg(size, std::ios::cur);
    }
}

/// OpenEXR 3.1 allocates the size an attribute claims before reading it: a 282-byte file that
/// claims a 1.3 GB string takes ~20 s and 1.4 GB to be rejected (found by cl_fuzz_exr). So the
/// headers are walked first: every attribute must fit in the file. Anything that is not an EXR
/// (no magic number) is left to OpenImageIO.
Status check_exr_headers(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::error_code ec;
    const auto file_size = fs::file_size(path, ec);
    unsigned char head[8] = {};
    if (!in || ec || !in.read(reinterpret_cast<char*>(head), 8)) return Ok{};
    if (head[0] != 0x76 || head[1] != 0x2f || head[2] != 0x31 || head[3] != 0x01) return Ok{};
    constexpr unsigned char k_multipart_bit = 0x10; // bit 12 of the version field
    const bool multipart = (head[5] & k_multipart_bit) != 0;
    // Multi-part files list headers until an empty one.
    for (int part = 0;; ++part) {
        const Expected<int> attributes = walk_exr_header(in, path, int64_t(file_size));
        if (!attributes) return attributes.error();
        if (!multipart || *attributes == 0) return Ok{};
    }
}

} // namespace

namespace {

/// Opens an image for reading. The file is opened as a stream first so that a missing or
/// unreadable file is reported with the OS's reason (io) and anything OpenImageIO then refuses
/// is the file's content (bad_input).
Expected<std::unique_ptr<OIIO::ImageInput>> open_image(const std::string& path) {
    {
        errno = 0;
        std::ifstream probe(path, std::ios::binary);
        if (!probe)
            return io_error(path, fmt::format("cannot open image: {}",
                                              errno ? std::strerror(errno) : "unknown error"));
    }
    if (Status header = check_exr_headers(path); !header) return header.error();
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        return make_error(SourceLoc{path},
                          fmt::format("not a readable image: {}", OIIO::geterror()));
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.deep || spec.depth > 1)
        return make_error(SourceLoc{path}, "deep and volume images are not supported");
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        return make_error(SourceLoc{path}, "image has no pixels");
    return in;
}

/// CRC-32 of PNG chunks (ISO 3309, the polynomial of PNG's specification, annex D).
uint32_t crc32_update(uint32_t crc, const unsigned char* p, size_t n) {
    static const auto table = [] {
        std::array<uint32_t, 256> t{};
        for (uint32_t i = 0; i < 256; ++i) {
            uint32_t c = i;
            for (int k = 0; k < 8; ++k)
                c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    crc = ~crc;
    for (size_t i = 0; i < n; ++i)
        crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

uint32_t big_endian(const unsigned char* p) {
    return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | uint32_t(p[3]);
}

/// libpng reports a damaged PNG on stderr (its default error handler, which OpenImageIO keeps)
/// before OpenImageIO returns the error, so the chunk structure is checked here first:
/// IHDR first, every chunk complete with a matching CRC, up to IEND. A file that passes can
/// still hold bad deflate data; OpenImageIO then reports it (and libpng prints its line).
Status check_png_chunks(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<unsigned char, 1 << 16> buf{};
    uint64_t offset = 8; // after the signature, which OpenImageIO has checked
    in.seekg(std::streamoff(offset));
    for (bool first = true;; first = false) {
        unsigned char head[8];
        if (!in.read(reinterpret_cast<char*>(head), 8))
            return make_error(
                SourceLoc{path},
                fmt::format("PNG is truncated: it ends at byte {} without its IEND "
                            "chunk",
                            offset + uint64_t(std::max<std::streamsize>(in.gcount(), 0))));
        const uint32_t length = big_endian(head);
        const std::string type(reinterpret_cast<const char*>(head + 4), 4);
        if (first && type != "IHDR")
            return make_error(SourceLoc{path}, "PNG does not start with its IHDR chunk");
        uint32_t crc = crc32_update(0, head + 4, 4);
        for (uint64_t left = length; left > 0;) {
            const auto n = std::streamsize(std::min<uint64_t>(left, buf.size()));
            in.read(reinterpret_cast<char*>(buf.data()), n);
            if (in.gcount() != n)
                return make_error(SourceLoc{path},
                                  fmt::format("PNG is truncated: chunk '{}' at byte {} declares {} "
                                              "bytes, the file ends {} bytes into it",
                                              type, offset, length,
                                              uint64_t(length) - left + uint64_t(in.gcount())));
            crc = crc32_update(crc, buf.data(), size_t(n));
            left -= uint64_t(n);
        }
        unsigned char stored[4];
        if (!in.read(reinterpret_cast<char*>(stored), 4))
            return make_error(
                SourceLoc{path},
                fmt::format("PNG is truncated: chunk '{}' at byte {} has no CRC", type, offset));
        if (big_endian(stored) != crc)
            return make_error(SourceLoc{path},
                              fmt::format("PNG chunk '{}' at byte {} is damaged (its CRC does not "
                                          "match)",
                                          type, offset));
        if (type == "IEND") return Ok{};
        offset += 12 + uint64_t(length);
    }
}

ImageHeader header_of(const OIIO::ImageSpec& spec) {
    ImageHeader h;
    h.data_width = spec.width;
    h.data_height = spec.height;
    // A format without a display window reports full_* = 0 or the data window itself.
    h.width = spec.full_width > 0 ? spec.full_width : spec.width;
    h.height = spec.full_height > 0 ? spec.full_height : spec.height;
    h.channels = spec.nchannels;
    return h;
}

Status check_size(const std::string& path, const ImageHeader& h, int64_t max_pixels) {
    const bool one_window = h.width == h.data_width && h.height == h.data_height;
    for (const auto& [w, ht, what] : {std::tuple{h.width, h.height, "display window"},
                                      std::tuple{h.data_width, h.data_height, "data window"}})
        if (int64_t(w) * int64_t(ht) > max_pixels)
            return make_error(SourceLoc{path},
                              fmt::format("image {}is {} x {} pixels: over the limit of {} pixels "
                                          "read into memory",
                                          one_window ? "" : fmt::format("{} ", what), w, ht,
                                          max_pixels));
    return Ok{};
}

/// A damaged header can claim far more pixels than its file can hold (the fuzzers found a 690-byte
/// EXR with a 2359300 x 4 data window that made OpenEXR allocate hundreds of MB before failing):
/// no codec of PNG or EXR expands its input more than deflate does, at most 1032:1 (RLE 64:1,
/// PIZ and B44/DWA less), so stored data beyond k_max_expansion times the file size, above a
/// floor that any legitimate small image stays under, is refused before anything is decoded.
Status check_expansion(const std::string& path, const OIIO::ImageSpec& spec) {
    constexpr int64_t k_max_expansion = 2048;               // twice deflate's bound
    constexpr int64_t k_always_allowed = int64_t(16) << 20; // 16 MiB: a 1080p half RGB image
    std::error_code ec;
    const auto file_bytes = std::filesystem::file_size(path, ec);
    if (ec) return Ok{}; // open_image has read it; a size it cannot tell is not this check's
    const int64_t stored = int64_t(spec.width) * int64_t(spec.height) *
                           int64_t(std::max(1, spec.nchannels)) * int64_t(spec.format.size());
    if (stored <= std::max(k_always_allowed, k_max_expansion * int64_t(file_bytes))) return Ok{};
    return make_error(SourceLoc{path},
                      fmt::format("image claims {} x {} pixels of {} channels ({} bytes) in a "
                                  "file of {} bytes: more than any PNG or EXR codec expands "
                                  "({}:1); the header is damaged",
                                  spec.width, spec.height, spec.nchannels, stored,
                                  uint64_t(file_bytes), k_max_expansion));
}

/// Copies the data window `data` (at offset (dx, dy) of the display window) into `display`.
void place(const Image& data, int dx, int dy, Image& display) {
    const int channels = display.channels();
    for (int y = 0; y < data.height(); ++y) {
        const int ty = y + dy;
        if (ty < 0 || ty >= display.height()) continue;
        for (int x = 0; x < data.width(); ++x) {
            const int tx = x + dx;
            if (tx < 0 || tx >= display.width()) continue;
            for (int c = 0; c < channels; ++c)
                display.at(tx, ty, c) = data.at(x, y, c);
        }
    }
}

} // namespace

Expected<ImageHeader> read_image_header(const std::string& path) {
    auto in = open_image(path);
    if (!in) return in.error();
    return header_of((*in)->spec());
}

Expected<Image> read_image(const std::string& path, ReadOptions options) {
    auto opened = open_image(path);
    if (!opened) return opened.error();
    OIIO::ImageInput& in = **opened;
    const OIIO::ImageSpec& spec = in.spec();
    const ImageHeader header = header_of(spec);
    if (Status s = check_size(path, header, options.max_pixels); !s) return s.error();
    if (Status s = check_expansion(path, spec); !s) return s.error();
    if (std::string_view(in.format_name()) == "png")
        if (Status s = check_png_chunks(path); !s) return s.error();
    const int channels = std::clamp(spec.nchannels, 1, std::max(1, options.max_channels));
    Image img;
    try {
        img = Image(header.width, header.height, channels);
        const bool same_window = spec.x == spec.full_x && spec.y == spec.full_y &&
                                 header.width == spec.width && header.height == spec.height;
        Image data = same_window ? Image() : Image(spec.width, spec.height, channels);
        Image& target = same_window ? img : data;
        if (!in.read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, target.data().data()))
            return make_error(SourceLoc{path},
                              fmt::format("cannot decode image: {}", in.geterror()));
        if (!same_window) place(data, spec.x - spec.full_x, spec.y - spec.full_y, img);
    } catch (const std::bad_alloc&) {
        return io_error(path, fmt::format("not enough memory to decode a {} x {} image",
                                          header.width, header.height));
    }
    bool srgb = options.encoding == Encoding::srgb;
    if (options.encoding == Encoding::automatic) {
        const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
        const float gamma = spec.get_float_attribute("oiio:Gamma", 0.0f);
        srgb =
            !is_float_format(spec.format) && !(cs == "Linear" || cs == "linear" || gamma == 1.0f);
    }
    if (srgb) {
        // Alpha (channel 3) is never encoded.
        for (int y = 0; y < img.height(); ++y)
            for (int x = 0; x < img.width(); ++x)
                for (int c = 0; c < std::min(channels, 3); ++c)
                    img.at(x, y, c) = float(srgb_to_linear(img.at(x, y, c)));
    }
    return img;
}

Status write_image(const std::string& path, const Image& image, WriteOptions options) {
    if (image.empty()) return io_error(path, "refusing to write an empty image");
    const std::string ext = lower_extension(path);
    const bool is_exr = ext == ".exr" || ext == ".hdr";
    OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
    if (ext == ".exr" && options.half) type = OIIO::TypeDesc::HALF;
    if (ext == ".png") type = OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(image.width(), image.height(), image.channels(), type);
    if (image.channels() == 4) spec.alpha_channel = 3;
    for (const auto& [k, v] : options.metadata)
        spec.attribute(k, v);

    std::vector<float> pixels = image.data();
    const bool encode = !is_exr && options.encoding != Encoding::linear;
    if (!is_exr) {
        for (size_t i = 0; i < pixels.size(); ++i) {
            float v = pixels[i];
            if (!std::isfinite(v)) v = std::isinf(v) && v > 0 ? 1.0f : 0.0f;
            const bool alpha = image.channels() == 4 && i % 4 == 3;
            if (encode && !alpha) v = float(linear_to_srgb(std::clamp(v, 0.0f, 1.0f)));
            pixels[i] = v;
        }
        spec.attribute("oiio:ColorSpace", encode ? "sRGB" : "Linear");
    }

    // Same-folder temporary + rename: atomic on POSIX, never a half-written target.
    const fs::path target(path);
    const fs::path tmp =
        target.parent_path() / fmt::format(".{}.tmp{}{}", target.stem().string(), ::getpid(), ext);
    {
        // Encoded in memory, then written by write_file: OIIO's PNG writer reports no error on a
        // full disk (it leaves an empty file), so its own file output cannot be trusted.
        std::vector<unsigned char> encoded;
        OIIO::Filesystem::IOVecOutput memory(encoded);
        auto out = OIIO::ImageOutput::create(tmp.string());
        if (!out) return io_error(path, fmt::format("no image writer for '{}'", ext));
        if (!out->supports("ioproxy") || !out->set_ioproxy(&memory))
            return io_error(path, fmt::format("the '{}' writer cannot encode in memory", ext));
        if (!out->open(tmp.string(), spec))
            return io_error(path, fmt::format("cannot write image: {}", out->geterror()));
        const bool ok = out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
        const bool closed = out->close();
        if (!ok || !closed)
            return io_error(path, fmt::format("cannot write image: {}", out->geterror()));
        const std::string_view bytes(reinterpret_cast<const char*>(encoded.data()), encoded.size());
        if (Status s = write_file(tmp, bytes); !s) {
            std::error_code ec;
            fs::remove(tmp, ec);
            return io_error(path, s.error().message);
        }
    }
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return io_error(path, fmt::format("cannot move image into place: {}", ec.message()));
    }
    return Ok{};
}

} // namespace cl
