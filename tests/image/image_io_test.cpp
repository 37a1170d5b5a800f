#include "core/image/color.h"
#include "core/image/image_io.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

using namespace cl;
namespace fs = std::filesystem;

namespace {
fs::path temp(const std::string& name) {
    return fs::temp_directory_path() / ("cl-img-" + std::to_string(::getpid()) + "-" + name);
}
} // namespace

TEST(Srgb, KnownValuesAndRoundTrip) {
    EXPECT_DOUBLE_EQ(srgb_to_linear(0.0), 0.0);
    EXPECT_DOUBLE_EQ(srgb_to_linear(1.0), 1.0);
    EXPECT_NEAR(srgb_to_linear(0.5), 0.21404114048223255, 1e-15); // ((0.5+0.055)/1.055)^2.4
    EXPECT_NEAR(linear_to_srgb(0.0031308), 0.0031308 * 12.92, 1e-15);
    for (double v = 0; v <= 1.0; v += 0.01)
        EXPECT_NEAR(srgb_to_linear(linear_to_srgb(v)), v, 1e-12);
}

TEST(ImageIo, ExrRoundTripIsExactAndKeepsNan) {
    Image img(5, 3, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x)
            img.set_rgb(x, y, {0.1f * float(x), 1e6f * float(y), -2.5f});
    img.at(2, 1, 1) = NAN;
    const fs::path p = temp("rt.exr");
    ASSERT_TRUE(write_image(p.string(), img));
    auto back = read_image(p.string());
    ASSERT_TRUE(back) << back.error().format();
    ASSERT_TRUE(back->same_shape(img));
    EXPECT_EQ(back->nan_count(), 1);
    for (size_t i = 0; i < img.data().size(); ++i)
        if (!std::isnan(img.data()[i])) EXPECT_EQ(back->data()[i], img.data()[i]);
    fs::remove(p);
}

TEST(ImageIo, PngIsSrgbEncodedAndDecoded) {
    Image img(2, 1, 3, 0.21404114f); // linear value of sRGB 0.5 -> 8-bit 128 (0.50196)
    const fs::path p = temp("rt.png");
    ASSERT_TRUE(write_image(p.string(), img));
    auto back = read_image(p.string());
    ASSERT_TRUE(back);
    // 8-bit quantisation: code 128 decodes to srgb_to_linear(128/255) = 0.21586.
    EXPECT_NEAR(back->at(0, 0, 0), srgb_to_linear(128.0 / 255.0), 1e-6);
    fs::remove(p);
}

TEST(ImageIo, FailedWriteLeavesNoFile) {
    Image img(2, 2, 3, 1.0f);
    const fs::path p = temp("no-such-dir") / "x.exr";
    EXPECT_FALSE(write_image(p.string(), img));
    EXPECT_FALSE(fs::exists(p));
    EXPECT_FALSE(write_image(temp("empty.exr").string(), Image()));
    EXPECT_FALSE(fs::exists(temp("empty.exr")));
}

TEST(ImageIo, MissingFileIsIoError) {
    auto r = read_image(temp("missing.exr").string());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().kind, ErrorKind::io);
}

// ---- hostile files: refused from the header, diagnosed, never a crash ------------------------

namespace {
const fs::path k_corpus_textures = fs::path(CL_SOURCE_DIR) / "tests/malformed/textures";

/// An EXR whose data window is `data` at (dx, dy) inside a display window of dw x dh.
void write_windowed_exr(const fs::path& p, const Image& data, int dx, int dy, int dw, int dh) {
    OIIO::ImageSpec spec(data.width(), data.height(), data.channels(), OIIO::TypeDesc::FLOAT);
    spec.x = dx;
    spec.y = dy;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = dw;
    spec.full_height = dh;
    auto out = OIIO::ImageOutput::create(p.string());
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(p.string(), spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, data.data().data())) << out->geterror();
    ASSERT_TRUE(out->close());
}
} // namespace

// A 69-byte PNG whose header claims 65535 x 65535 (64 GiB as float RGB): the header is read,
// the decode refused before any allocation (this used to throw std::bad_alloc).
TEST(ImageIoHostile, HugeHeaderIsRefusedBeforeDecoding) {
    const fs::path p = k_corpus_textures / "header_65535x65535.png";
    ASSERT_EQ(fs::file_size(p), 69u);
    auto h = read_image_header(p.string());
    ASSERT_TRUE(h) << h.error().format();
    EXPECT_EQ(h->width, 65535);
    EXPECT_EQ(h->height, 65535);
    auto img = read_image(p.string());
    ASSERT_FALSE(img);
    EXPECT_EQ(img.error().kind, ErrorKind::bad_input);
    EXPECT_NE(img.error().message.find("65535 x 65535 pixels: over the limit of 67108864"),
              std::string::npos)
        << img.error().message;
}

TEST(ImageIoHostile, TruncatedAndNonImageFilesAreBadInput) {
    auto cut = read_image((k_corpus_textures / "truncated.png").string());
    ASSERT_FALSE(cut);
    EXPECT_EQ(cut.error().kind, ErrorKind::bad_input);
    EXPECT_NE(cut.error().message.find("PNG is truncated: chunk 'IDAT' at byte 33"),
              std::string::npos)
        << cut.error().message;
    auto text = read_image((k_corpus_textures / "not_an_image.png").string());
    ASSERT_FALSE(text);
    EXPECT_EQ(text.error().kind, ErrorKind::bad_input);
    EXPECT_NE(text.error().message.find("not a readable image"), std::string::npos)
        << text.error().message;
    // A missing file names the OS's reason.
    auto missing = read_image(temp("missing.png").string());
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().kind, ErrorKind::io);
    EXPECT_NE(missing.error().message.find("No such file or directory"), std::string::npos)
        << missing.error().message;
}

// EXR data window vs display window: a 4 x 2 data window at (5, 1) of a 12 x 4 display window
// reads back as 12 x 4 with the data at columns 5..8, rows 1..2, and 0 elsewhere.
TEST(ImageIoWindows, DataWindowIsPlacedInTheDisplayWindow) {
    Image data(4, 2, 3);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x)
            data.set_rgb(x, y, {float(1 + x), float(10 + y), 0.5f});
    const fs::path p = temp("window.exr");
    write_windowed_exr(p, data, 5, 1, 12, 4);
    auto h = read_image_header(p.string());
    ASSERT_TRUE(h) << h.error().format();
    EXPECT_EQ(h->width, 12);
    EXPECT_EQ(h->data_width, 4);
    auto img = read_image(p.string());
    fs::remove(p);
    ASSERT_TRUE(img) << img.error().format();
    ASSERT_EQ(img->width(), 12);
    ASSERT_EQ(img->height(), 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 12; ++x) {
            const bool inside = x >= 5 && x < 9 && y >= 1 && y < 3;
            const Vec3f expect = inside ? data.rgb(x - 5, y - 1) : Vec3f(0.0f);
            EXPECT_EQ(img->rgb(x, y), expect) << x << "," << y;
        }
}

// Overscan: a data window larger than the display window keeps only the display window.
TEST(ImageIoWindows, DataOutsideTheDisplayWindowIsDropped) {
    Image data(6, 3, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 6; ++x)
            data.set_rgb(x, y, {float(x), float(y), 1.0f});
    const fs::path p = temp("overscan.exr");
    write_windowed_exr(p, data, -1, -1, 4, 1);
    auto img = read_image(p.string());
    fs::remove(p);
    ASSERT_TRUE(img) << img.error().format();
    ASSERT_EQ(img->width(), 4);
    ASSERT_EQ(img->height(), 1);
    for (int x = 0; x < 4; ++x)
        EXPECT_EQ(img->rgb(x, 0), data.rgb(x + 1, 1)) << x;
}
