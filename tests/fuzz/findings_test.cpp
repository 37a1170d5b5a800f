// The fuzzers' findings, replayed on every test run: each file of tests/malformed/files/ is read
// by the reader its extension names (.png/.exr: read_image, .obj: load_obj) and must come back
// as a diagnostic that names the file, not as a crash, a sanitizer report or a loaded result.
// Scene findings are TOML files in tests/malformed/ itself (the CLI and loader corpus tests).

#include "core/image/image_io.h"
#include "core/scene/obj.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace cl {
namespace {

namespace fs = std::filesystem;

fs::path files_dir() {
    return fs::path(CL_SOURCE_DIR) / "tests" / "malformed" / "files";
}

std::vector<std::string> file_names() {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(files_dir()))
        if (e.is_regular_file()) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

/// The reader for the file's extension; a file with another extension fails the test, so that
/// a finding is never added where nothing reads it.
Diagnostic read_expecting_error(const fs::path& file) {
    const std::string ext = file.extension().string();
    if (ext == ".png" || ext == ".exr") {
        Expected<Image> image = read_image(file.string());
        if (image) return make_error({}, "read_image accepted it");
        return image.error();
    }
    if (ext == ".obj") {
        Expected<ObjMesh> mesh = load_obj(file, file.string());
        if (mesh) return make_error({}, "load_obj accepted it");
        return mesh.error();
    }
    return make_error({}, "no reader for extension '" + ext + "'");
}

class FuzzFinding : public ::testing::TestWithParam<std::string> {};

TEST_P(FuzzFinding, IsRejectedWithADiagnostic) {
    const fs::path file = files_dir() / GetParam();
    const Diagnostic d = read_expecting_error(file);
    EXPECT_EQ(d.loc.file, file.string()) << d.format();
    EXPECT_FALSE(d.message.empty());
    EXPECT_FALSE(d.format().empty());
}

INSTANTIATE_TEST_SUITE_P(Files, FuzzFinding, ::testing::ValuesIn(file_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string n = info.param;
                             for (char& c : n)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return n;
                         });

// cl_fuzz_exr: a 282-byte EXR whose string attribute claims 1.3 GB. OpenEXR 3.1 allocates what
// an attribute claims before reading it (~20 s and 1.4 GB to reject this file), so read_image
// must reject it from the header alone, before OpenImageIO opens it.
TEST(FuzzFinding, ExrAttributeLargerThanTheFileIsRejectedFromTheHeader) {
    const fs::path file = files_dir() / "exr_attribute_larger_than_file.exr";
    const Expected<Image> image = read_image(file.string());
    ASSERT_FALSE(image);
    EXPECT_NE(image.error().message.find("corrupt EXR header"), std::string::npos)
        << image.error().format();
}

// cl_fuzz_exr: a 690-byte pxr24 EXR whose data window is 2359300 x 4 (a 4 x 4 display window).
// OpenEXR allocated hundreds of MB (out of memory under the fuzzer's ASan) before its zlib
// failed; read_image refuses it from the claimed size against the file's, before decoding.
TEST(FuzzFinding, ExrDataWindowBeyondAnyCodecsExpansionIsRejectedBeforeDecoding) {
    const fs::path file = files_dir() / "exr_data_window_claims_9m_pixels_in_690_bytes.exr";
    const Expected<Image> image = read_image(file.string());
    ASSERT_FALSE(image);
    EXPECT_NE(image.error().message.find("more than any PNG or EXR codec expands"),
              std::string::npos)
        << image.error().format();
}

} // namespace
} // namespace cl
