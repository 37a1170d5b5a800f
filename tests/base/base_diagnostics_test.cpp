#include "core/base/diagnostics.h"
#include "core/base/rng.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace cl;

TEST(Diagnostic, FormatHasPositionSourceLineAndCaret) {
    const auto file = std::filesystem::temp_directory_path() /
                      ("cl-diag-" + std::to_string(::getpid()) + ".toml");
    std::ofstream(file) << "first line\nradius = -1.0\n";
    Diagnostic d = make_error(SourceLoc{file.string(), 2, 10}, "radius must be > 0");
    const std::string text = d.format();
    EXPECT_EQ(text, file.string() +
                        ":2:10: error: radius must be > 0\n    radius = -1.0\n             ^\n");
    std::filesystem::remove(file);
}

TEST(Diagnostic, WithoutPositionOrFile) {
    EXPECT_EQ(make_error(SourceLoc{}, "boom").format(), "error: boom\n");
    EXPECT_EQ(make_error(SourceLoc{"x.exr", 0, 0}, "boom").format(), "x.exr: error: boom\n");
}

TEST(Diagnostic, ExitCodes) {
    EXPECT_EQ(exit_code(ErrorKind::bad_input), 2);
    EXPECT_EQ(exit_code(ErrorKind::io), 2);
    EXPECT_EQ(exit_code(ErrorKind::tool), 3);
}

TEST(Expected, HoldsValueOrError) {
    Expected<int> a = 3;
    Expected<int> b = make_error(SourceLoc{}, "no");
    ASSERT_TRUE(a);
    EXPECT_EQ(*a, 3);
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().message, "no");
}

TEST(Rng, SameSampleSameNumbersDifferentSampleDifferent) {
    Rng a = Rng::for_sample(3, 7, 11, 0), b = Rng::for_sample(3, 7, 11, 0),
        c = Rng::for_sample(3, 7, 12, 0), d = Rng::for_sample(4, 7, 11, 0),
        e = Rng::for_sample(3, 7, 11, 1);
    const uint32_t va = a.next_u32();
    EXPECT_EQ(va, b.next_u32());
    EXPECT_NE(va, c.next_u32());
    EXPECT_NE(va, d.next_u32());
    EXPECT_NE(va, e.next_u32());
}

TEST(Rng, FloatsInUnitIntervalWithPlausibleMean) {
    Rng r = Rng::for_sample(0, 0, 0);
    double sum = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        const float f = r.next_float();
        ASSERT_GE(f, 0.0f);
        ASSERT_LT(f, 1.0f);
        sum += f;
    }
    // Mean of U(0,1) is 1/2 with standard error sqrt(1/12/n) = 9.1e-4; 5 sigma.
    EXPECT_NEAR(sum / n, 0.5, 5 * 9.1e-4);
}

#include "core/base/hash.h"

// FIPS 180-4 / NIST CSRC example vectors.
TEST(Sha256, NistVectors) {
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    Sha256 h; // a million 'a', fed in uneven pieces
    std::string chunk(997, 'a');
    size_t left = 1000000;
    while (left > 0) {
        const size_t n = std::min(left, chunk.size());
        h.update(std::string_view(chunk).substr(0, n));
        left -= n;
    }
    EXPECT_EQ(h.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}
