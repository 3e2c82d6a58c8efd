// PackObjText / UnpackObjText (obj_pack.h): the exact bytes back for every text, small columns
// for real meshes, and a clear error for a damaged packed form.
#include "hoi/mesh/obj_pack.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hoi/core/file.h"
#include "hoi/core/random.h"
#include "hoi/mesh/obj_text.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace hoi::mesh {
namespace {

using ::testing::HasSubstr;

std::string RoundTrip(const std::string& text) {
  const std::optional<std::string> packed = PackObjText(text);
  return packed ? UnpackObjText(*packed, "test") : text;
}

TEST(ObjPack, EveryTextComesBackByteForByte) {
  const std::vector<std::string> texts = {
      "v 1 2 3",
      "v 1 2 3\n",
      "v 1 2 3\n\n\nf 1 2 3\n",
      "# comment\nv 0.0619605 -0.62613 12\nv 0.166423 -0.626132 -0.256994 0.380392 0.278431 0.266667\n",
      "v -0 -0.0 0.000 -0.000100 0.5 -10.25\n",                                      // signed zeros, trailing zeros
      "v 1e-05 2 3\nv 1 2 3\n",                                                      // an exponent: kept as a double
      "v 1e-5 2 3\nv 1E-05 2 3\nv 0.30000000000000004 0.1 0.3000000000000000444\n",  // not fmt's: text
      "v 0.1234567891 1 1\nv 12345678901 1 1\nv inf nan -inf\nv infinity 1 1\n",
      "v 1  2 3\nv 1 2 3 \nv 01 2 3\nv .5 1 1\nv 5. 1 1\n",  // none of these pack
      "v 1 2 3\r\nv 4 5 6\r\n",                              // CRLF: text
      "f 1/1/1 2/2/2 3/3/3\nf 1 2 3\nf 4 5 6\nf 7 8 9",
      "vt 0.5 0.25\nvn 0 0 1\nvn 0 0 -1\nusemtl a\nf 1 2 3 4\n",
      "v\nv \nvv 1 2\nV 1 2 3\nf\n",
      "v 123456789012345678 1 1\nv 1234567890123456789 1 1\n",  // 18 digits pack, 19 do not
      "v 0.123456789012345678901234567890 1\nv 0.1234567890123456789012345678901 1\n",
      std::string("v 1 2 3\nv 4 5 6\0f 1 2 3\n", 24),
      "v 9223372036854775 -922337203685477580 1\nv -922337203685477580 922337203685477580 1\n",
  };
  for (const std::string& t : texts) EXPECT_EQ(RoundTrip(t), t) << t;
  std::string many = "f";
  for (int i = 1; i <= 31; ++i) many += " " + std::to_string(i);
  EXPECT_EQ(RoundTrip(many + "\n" + many + " 32\n"), many + "\n" + many + " 32\n");  // 31 pack, 32 do not
}

TEST(ObjPack, TextWithoutAnObjLineIsNotPacked) {
  EXPECT_FALSE(PackObjText(""));
  EXPECT_FALSE(PackObjText("\n\n"));
  EXPECT_FALSE(PackObjText("# only a comment\nmtllib a.mtl\n"));
  EXPECT_FALSE(PackObjText("\x89PNG\r\n\x1a\n binary bytes"));
  EXPECT_TRUE(PackObjText("# one vertex\nv 0 0 0\n"));
}

// Seeded random OBJ-like texts: numbers of every shape, keywords, stray spaces and bytes.
TEST(ObjPack, RandomObjLikeTextsComeBack) {
  auto rng = Xoshiro256StarStar::FromSplitMix64Sequence(20261218);
  const std::vector<std::string> keywords = {"v", "vn", "vt", "f", "#", "o", "v", "f"};
  const std::vector<std::string> pieces = {"0", "-", ".", "1", "9", "00", "e-5", " ", "", "\r", "7"};
  for (int trial = 0; trial < 300; ++trial) {
    std::string text;
    const int lines = static_cast<int>(rng.Next() % 40);
    for (int l = 0; l < lines; ++l) {
      text += keywords[rng.Next() % keywords.size()];
      const int n = static_cast<int>(rng.Next() % 8);
      for (int j = 0; j < n; ++j) {
        text += ' ';
        const int k = 1 + static_cast<int>(rng.Next() % 5);
        for (int p = 0; p < k; ++p) text += pieces[rng.Next() % pieces.size()];
      }
      if (rng.Next() % 10) text += '\n';
    }
    ASSERT_EQ(RoundTrip(text), text) << "trial " << trial << ":\n" << text;
  }
}

// hoikit's own writer (shortest round-trip numbers, e.g. 0.30000000000000004 and 1e-05).
TEST(ObjPack, OurWritersOutputComesBack) {
  TriangleMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0.1 + 0.2, -1.0 / 3.0, 1e-5, 12.5, 0, -0.0, 1.0 / 7.0, 2.0, -3.0, 1e300, -1e-300, 0.25;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  const std::string text = FormatObjText(m);
  EXPECT_EQ(RoundTrip(text), text);
}

// Numbers of more than 9 digits are kept as doubles when fmt's shortest form gives them back,
// as digits otherwise: both come back.
TEST(ObjPack, LongNumbersComeBackWhicheverWayTheyAreKept) {
  std::string text;
  auto rng = Xoshiro256StarStar::FromSplitMix64Sequence(7);
  for (int i = 0; i < 200; ++i) {
    const double x = static_cast<double>(rng.Next() >> 11) * 0x1.0p-53 - 0.5;
    text += fmt::format("v {} {} {:.12f}\n", x, x * 1e-7, x);  // shortest, shortest with exponent, 12 digits
  }
  const std::optional<std::string> packed = PackObjText(text);
  ASSERT_TRUE(packed);
  EXPECT_EQ(UnpackObjText(*packed, "long"), text);
}

TEST(ObjPack, RealMeshesComeBackAndPackToFewBytes) {
  const auto sheep = hoi::testing::TestData("open3dhoi/sheep");
  HOI_SKIP_WITHOUT_TEST_DATA(sheep / "h_mesh.obj");
  for (const char* name : {"h_mesh.obj", "obj_pcd_h_align.obj"}) {
    const std::string text = ReadFileToString(sheep / name);
    const std::optional<std::string> packed = PackObjText(text);
    ASSERT_TRUE(packed) << name;
    EXPECT_EQ(UnpackObjText(*packed, name), text) << name;
    // Open3D's text spends about 8 bytes on a number; packed, it is a format byte and a
    // difference of neighbours of about 2 (measured: 0.44 and 0.40 of the text).
    EXPECT_LT(packed->size(), text.size() / 2) << name << ": " << packed->size() << " of " << text.size();
    EXPECT_GT(packed->size(), text.size() / 4) << name << ": " << packed->size() << " of " << text.size();
  }
}

TEST(ObjPack, DamagedPackedFormIsAnErrorNamingIt) {
  const std::string text = "# mesh\nv 0.5 1.25 -2\nv 0.75 1.5 -2.25\nf 1 2 1\n";
  const std::string packed = *PackObjText(text);
  for (std::size_t n = 0; n < packed.size(); ++n) {
    EXPECT_THAT(hoi::testing::ErrorOf([&] { UnpackObjText(packed.substr(0, n), "store x: sample a/b asset m.obj"); }),
                HasSubstr("store x: sample a/b asset m.obj: packed OBJ text"))
        << "cut at " << n;
  }
  std::string bad = packed;
  bad[0] = 2;
  EXPECT_THAT(hoi::testing::ErrorOf([&] { UnpackObjText(bad, "m.obj"); }), HasSubstr("has version 2, not 1"));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { UnpackObjText(packed + "x", "m.obj"); }), HasSubstr("bytes left over"));
  // Every single-byte change either throws or gives other text (never the same, never a crash).
  for (std::size_t i = 0; i < packed.size(); ++i) {
    for (const int flip : {0x01, 0x80, 0xff}) {
      std::string p = packed;
      p[i] = static_cast<char>(p[i] ^ flip);
      try {
        EXPECT_NE(UnpackObjText(p, "m.obj"), text) << "byte " << i;
      } catch (const Error&) {
      }
    }
  }
}

}  // namespace
}  // namespace hoi::mesh
