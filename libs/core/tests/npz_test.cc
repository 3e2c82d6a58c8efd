#include "hoi/core/npz.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace fs = std::filesystem;

namespace hoi {
namespace {

using hoi::testing::ErrorOf;

fs::path SmplxDir() { return hoi::testing::TestData("smplx"); }

TEST(Npy, RoundTripKeepsTypeShapeAndValues) {
  const std::vector<double> v = {1.5, -2.25, 3.0, 1e-300, 7.0, 8.0};
  const NpyArray a = NpyArray::FromDoubles({2, 3}, v);
  const std::string bytes = SerializeNpy(a);
  const NpyParseResult r =
      ParseNpy(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "mem");
  ASSERT_FALSE(r.is_object);
  EXPECT_EQ(r.array.type, NpyType::kFloat64);
  EXPECT_EQ(r.array.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(r.array.ToDoubles(), v);
  EXPECT_EQ((bytes.size() - 48) % 64, 0u);
}

TEST(Npy, HeaderIsNumpyCompatible) {
  const NpyArray a = NpyArray::FromBools({3}, {true, false, true});
  const std::string bytes = SerializeNpy(a);
  ASSERT_GE(bytes.size(), 64u + 3);
  EXPECT_EQ(bytes.substr(10, 57), "{'descr': '|b1', 'fortran_order': False, 'shape': (3,), }");
  ASSERT_EQ(bytes.size(), 128u + 3);  // header padded to a multiple of 64, as numpy does
  EXPECT_EQ(bytes[127], '\n');
  EXPECT_EQ(bytes.substr(128), std::string("\x01\x00\x01", 3));
}

TEST(Npy, ParsesVersion2BigEndianAndFortranOrder) {
  // Version 2.0 header, big-endian int32, shape (2, 3) in Fortran order.
  std::string dict = "{'descr': '>i4', 'fortran_order': True, 'shape': (2, 3), }\n";
  std::string s("\x93NUMPY\x02\x00", 8);
  const std::uint32_t len = static_cast<std::uint32_t>(dict.size());
  s.append(reinterpret_cast<const char*>(&len), 4);
  s += dict;
  // Fortran order of [[1,2,3],[4,5,6]] is 1,4,2,5,3,6.
  for (int v : {1, 4, 2, 5, 3, 6}) {
    s.push_back(0);
    s.push_back(0);
    s.push_back(0);
    s.push_back(static_cast<char>(v));
  }
  const NpyParseResult r = ParseNpy(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), "mem");
  EXPECT_EQ(r.array.type, NpyType::kInt32);
  EXPECT_EQ(r.array.ToInt64s(), (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
}

TEST(Npy, TruncatedDataNamesSource) {
  std::string bytes = SerializeNpy(NpyArray::FromDoubles({4}, std::vector<double>{1, 2, 3, 4}));
  bytes.resize(bytes.size() - 5);
  const std::string e = ErrorOf([&] {
    ParseNpy(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "x.npz: key 'k'");
  });
  EXPECT_NE(e.find("x.npz: key 'k'"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(Npz, WriteReadRoundTripIsDeterministic) {
  const ScopedTempDir dir_tmp("hoi_npz_test_rt");
  const fs::path& dir = dir_tmp.path();
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("a", NpyArray::FromFloats({2, 2}, std::vector<float>{1, 2, 3, 4}));
  arrays.emplace_back("idx", NpyArray::FromUInt32s({3}, std::vector<std::uint32_t>{7, 8, 4294967295u}));
  arrays.emplace_back("flags", NpyArray::FromBools({2}, {false, true}));
  WriteNpz(dir / "one.npz", arrays);
  WriteNpz(dir / "two.npz", arrays);
  EXPECT_EQ(ReadFileToString(dir / "one.npz"), ReadFileToString(dir / "two.npz"));
  const NpzFile f = NpzFile::Read(dir / "one.npz");
  EXPECT_EQ(f.Keys(), (std::vector<std::string>{"a", "flags", "idx"}));
  EXPECT_EQ(f.Get("a", {2, 2}).ToDoubles(), (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(f.Get("idx").ToInt64s()[2], 4294967295LL);
  EXPECT_EQ(f.Get("flags").type, NpyType::kBool);
  fs::remove_all(dir);
}

// CRC-32 (IEEE, reflected, polynomial 0xEDB88320) one bit at a time: an independent check of
// the table-driven CRC the stored-archive writer puts into the zip headers.
std::uint32_t BitwiseCrc32(std::string_view data) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char ch : data) {
    crc ^= ch;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::uint32_t Get32(const std::string& b, std::size_t at) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3])) << 24;
}

TEST(Npz, StoredEntriesCarryTheCrc32OfTheirData) {
  ASSERT_EQ(BitwiseCrc32("123456789"), 0xCBF43926u);  // the standard check value
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("w", NpyArray::FromDoubles({3}, std::vector<double>{0.25, -1.5, 1e10}));
  arrays.emplace_back("f", NpyArray::FromUInt32s({2}, std::vector<std::uint32_t>{1, 0xFFFFFFFFu}));
  const std::string zip = SerializeNpz(arrays);
  std::size_t at = 0;
  for (const auto& [key, array] : arrays) {
    ASSERT_LE(at + 30, zip.size());
    ASSERT_EQ(Get32(zip, at), 0x04034b50u) << "local header of " << key;
    const std::uint32_t crc = Get32(zip, at + 14), size = Get32(zip, at + 22);
    const std::size_t name_len = static_cast<unsigned char>(zip[at + 26]) | static_cast<unsigned char>(zip[at + 27])
                                                                                << 8;
    const std::size_t data_at = at + 30 + name_len;
    ASSERT_LE(data_at + size, zip.size());
    const std::string payload = zip.substr(data_at, size);
    EXPECT_EQ(payload, SerializeNpy(array));
    EXPECT_EQ(crc, BitwiseCrc32(payload)) << key;
    at = data_at + size;
  }
}

TEST(Npz, DeflateArchivesRoundTripAndAreSmaller) {
  const ScopedTempDir dir_tmp("hoi_npz_test_deflate");
  const fs::path& dir = dir_tmp.path();
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("zeros", NpyArray::FromFloats({1000, 3}, std::vector<float>(3000, 0.0f)));
  arrays.emplace_back("ramp", NpyArray::FromInt64s({5}, std::vector<std::int64_t>{1, 2, 3, 4, -5}));
  WriteNpz(dir / "c.npz", arrays, NpzCompression::kDeflate);
  WriteNpz(dir / "c2.npz", arrays, NpzCompression::kDeflate);
  WriteNpz(dir / "s.npz", arrays);
  EXPECT_EQ(ReadFileToString(dir / "c.npz"), ReadFileToString(dir / "c2.npz"));
  EXPECT_LT(fs::file_size(dir / "c.npz") * 4, fs::file_size(dir / "s.npz"));
  const NpzFile f = NpzFile::Read(dir / "c.npz");
  EXPECT_EQ(f.Get("zeros", {1000, 3}).data, arrays[0].second.data);
  EXPECT_EQ(f.Get("ramp").ToInt64s(), (std::vector<std::int64_t>{1, 2, 3, 4, -5}));
  fs::remove_all(dir);
}

TEST(Npz, ErrorsNameFileAndKey) {
  const ScopedTempDir dir_tmp("hoi_npz_test_err");
  const fs::path& dir = dir_tmp.path();
  WriteNpz(dir / "m.npz", {{"w", NpyArray::FromDoubles({3}, std::vector<double>{1, 2, 3})}});
  const NpzFile f = NpzFile::Read(dir / "m.npz");
  std::string e = ErrorOf([&] { f.Get("missing"); });
  EXPECT_NE(e.find("m.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("missing key 'missing'"), std::string::npos) << e;
  e = ErrorOf([&] { f.Get("w", {3, 2}); });
  EXPECT_NE(e.find("key 'w' has shape (3,), expected (3, 2)"), std::string::npos) << e;

  WriteFileAtomic(dir / "text.npz", "hello, this is not a zip file at all");
  e = ErrorOf([&] { NpzFile::Read(dir / "text.npz"); });
  EXPECT_NE(e.find("text.npz: not a zip archive"), std::string::npos) << e;

  std::string bytes = ReadFileToString(dir / "m.npz");
  WriteFileAtomic(dir / "cut.npz", bytes.substr(0, bytes.size() / 2));
  e = ErrorOf([&] { NpzFile::Read(dir / "cut.npz"); });
  EXPECT_NE(e.find("cut.npz: truncated or corrupt"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(Npz, ReadsNumpyStoredAndDeflateArchives) {
  HOI_SKIP_WITHOUT_TEST_DATA(SmplxDir() / "model_stored.npz");
  const NpzFile stored = NpzFile::Read(SmplxDir() / "model_stored.npz");
  const NpzFile deflate = NpzFile::Read(SmplxDir() / "model_deflate.npz");
  EXPECT_EQ(stored.Keys().size(), 20u);  // 22 entries, 2 pickled object arrays skipped
  EXPECT_EQ(stored.SkippedObjectKeys().size(), 2u);
  EXPECT_EQ(stored.Keys(), deflate.Keys());
  for (const std::string& k : stored.Keys()) {
    EXPECT_EQ(stored.Get(k).data, deflate.Get(k).data) << k;
    EXPECT_EQ(stored.Get(k).shape, deflate.Get(k).shape) << k;
  }
  const NpyArray& kt = stored.Get("kintree_table", {2, 55});
  EXPECT_EQ(kt.type, NpyType::kInt64);
  EXPECT_EQ(kt.ToInt64s()[0], 4294967295LL);
  EXPECT_EQ(stored.Get("f").type, NpyType::kUInt32);
  EXPECT_EQ(stored.Get("allow_pickle").type, NpyType::kBool);
  EXPECT_EQ(stored.Get("shapedirs", {280, 3, 400}).NumElements(), 280 * 3 * 400);
  const std::string e = ErrorOf([&] { stored.Get("joint2num"); });
  EXPECT_NE(e.find("pickled"), std::string::npos) << e;
}

// --- hostile archives: sizes claimed before allocating, CRC-32 checked ---

// A stored .npz of one float64 array of 1000 values; offsets of its local header.
std::string OneEntryNpz() {
  std::vector<double> v(1000);
  for (int i = 0; i < 1000; ++i) v[i] = 0.5 * i;
  return SerializeNpz({{"a", NpyArray::FromDoubles({1000}, v)}});
}

void Put32At(std::string& s, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + k] = static_cast<char>((v >> (8 * k)) & 0xff);
}

NpzFile ReadNpzBytes(const std::string& bytes) {
  return NpzFile::ReadBytes(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "m.npz");
}

TEST(Npz, EntryClaimingFourGigabytesIsRefusedBeforeAllocating) {
  std::string z = OneEntryNpz();
  ASSERT_EQ(NpzFile::ReadBytes(std::span(reinterpret_cast<const std::uint8_t*>(z.data()), z.size()), "m.npz")
                .Get("a")
                .NumElements(),
            1000);
  // Uncompressed size in the central directory (offset 24 of its record) and the local header (22).
  const std::size_t central = z.rfind(std::string("PK\x01\x02", 4));
  ASSERT_NE(central, std::string::npos);
  Put32At(z, central + 24, 0xFFFFFFF0u);
  Put32At(z, 22, 0xFFFFFFF0u);
  EXPECT_THAT(ErrorOf([&] { ReadNpzBytes(z); }), ::testing::HasSubstr("key 'a': entry claims 4294967280 bytes"));
}

TEST(Npz, EntryOverTheLimitIsRefused) {
  const std::string z = OneEntryNpz();
  EXPECT_THAT(ErrorOf([&] {
                NpzFile::ReadBytes(std::span(reinterpret_cast<const std::uint8_t*>(z.data()), z.size()), "m.npz", 4096);
              }),
              ::testing::HasSubstr("over the limit of 4096 bytes"));
}

TEST(Npz, FlippedDataByteFailsTheCrc) {
  std::string z = OneEntryNpz();
  z[30 + 5 + 128 + 800] ^= 0x10;  // inside the data of a.npy (local header 30 + name 5 + npy header 128)
  EXPECT_THAT(ErrorOf([&] { ReadNpzBytes(z); }), ::testing::HasSubstr("key 'a': CRC-32 mismatch"));
}

// A version 1.0 .npy image of float64 data with the given shape text and 16 data bytes.
std::vector<std::uint8_t> NpyWithShape(const std::string& shape) {
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }\n";
  std::string out("\x93NUMPY\x01\x00", 8);
  out.push_back(static_cast<char>(dict.size() & 0xff));
  out.push_back(static_cast<char>(dict.size() >> 8));
  out += dict + std::string(16, '\0');
  return std::vector<std::uint8_t>(out.begin(), out.end());
}

TEST(Npy, ShapeWhoseSizeOverflowsIsRefusedNotAllocated) {
  EXPECT_EQ(ParseNpy(NpyWithShape("(2,)"), "x.npy").array.NumElements(), 2);
  EXPECT_THAT(ErrorOf([&] { ParseNpy(NpyWithShape("(4294967296, 4294967296, 16)"), "x.npy"); }),
              ::testing::HasSubstr("x.npy: truncated .npy data"));
  EXPECT_THAT(ErrorOf([&] { ParseNpy(NpyWithShape("(99999999999999999999,)"), "x.npy"); }),
              ::testing::HasSubstr("shape entry too large"));
}

}  // namespace
}  // namespace hoi
