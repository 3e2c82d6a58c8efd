// hoi/core/json.h: each reader's accepted shapes and its refusals, with the error text (the
// document and the value's JSON pointer named).

#include "hoi/core/json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hoi/core/error.h"
#include "hoi/testing/errors.h"

namespace hoi {
namespace {

using hoi::testing::ErrorOf;
using nlohmann::json;
using ::testing::HasSubstr;

constexpr JsonShape kWrapped = JsonShape::kSingletonLists;

TEST(JsonView, PointersAndWhereNameTheDocumentAndTheValue) {
  const json doc = json::parse(R"({"K": [[1, 2], [3, 4]], "a/b": {"~x": 5}})");
  const JsonView root(doc, "cal.json");
  EXPECT_EQ(root.Where(), "cal.json");
  EXPECT_EQ(root.At("K").At(1).At(0).pointer(), "/K/1/0");
  EXPECT_EQ(root.At("K").At(1).At(0).Where(), "cal.json: /K/1/0");
  EXPECT_EQ(root.At("a/b").At("~x").pointer(), "/a~1b/~0x");  // RFC 6901 escapes
  EXPECT_EQ(JsonView(doc).At("K").Where(), "/K");
  EXPECT_EQ(JsonView(doc).Where(), "JSON value");
  EXPECT_TRUE(root.Has("K"));
  EXPECT_FALSE(root.Has("k"));
  EXPECT_FALSE(root.At("K").Has("K"));  // an array has no keys
  EXPECT_EQ(ErrorOf([&] { root.At("k"); }), "cal.json: missing key 'k'");
  EXPECT_EQ(ErrorOf([&] { root.At("K").At(2); }), "cal.json: /K: expected a list with an element 2, got [[1,2],[3,4]]");
  EXPECT_EQ(ErrorOf([&] { root.At("K").At("x"); }), "cal.json: /K: expected an object with key 'x', got [[1,2],[3,4]]");
}

TEST(ReadFinite, AcceptsNumbersAndWrappedNumbers) {
  const json doc = json::parse(R"({"i": 3, "f": -2.5, "w": [7.25], "ww": [[1e-300]]})");
  const JsonView root(doc, "p.json");
  EXPECT_EQ(ReadFinite(root.At("i")), 3.0);
  EXPECT_EQ(ReadFinite(root.At("f")), -2.5);
  EXPECT_EQ(ReadFinite(root.At("w"), kWrapped), 7.25);
  EXPECT_EQ(ReadFinite(root.At("ww"), kWrapped), 1e-300);
  // Without kSingletonLists a list is not a number.
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("w")); }), "p.json: /w: expected a number, got array [7.25]");
}

TEST(ReadFinite, RefusesNaNAndInfinityHoweverTheyAreSpelled) {
  json doc = json::parse(R"({"null": null, "nan": "NaN", "inf": "-Infinity", "s": "3", "b": true, "o": {}})");
  doc["mem"] = std::numeric_limits<double>::quiet_NaN();  // a document built in memory
  doc["big"] = std::numeric_limits<double>::infinity();
  const JsonView root(doc, "p.json");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("null")); }),
            "p.json: /null: not a finite number (NaN/Infinity are refused), got null");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("nan")); }),
            "p.json: /nan: not a finite number (NaN/Infinity are refused), got \"NaN\"");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("inf")); }),
            "p.json: /inf: not a finite number (NaN/Infinity are refused), got \"-Infinity\"");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("mem")); }),
            "p.json: /mem: not a finite number (NaN/Infinity are refused), got nan");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("big")); }),
            "p.json: /big: not a finite number (NaN/Infinity are refused), got inf");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("s")); }), "p.json: /s: expected a number, got string \"3\"");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("b")); }), "p.json: /b: expected a number, got boolean true");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(root.At("o"), kWrapped); }), "p.json: /o: expected a number, got object {}");
  // A wrapped NaN is named at its own place.
  const json wrapped = json::parse(R"({"x": [[null]]})");
  EXPECT_EQ(ErrorOf([&] { ReadFinite(JsonView(wrapped, "q.json").At("x"), kWrapped); }),
            "q.json: /x/0/0: not a finite number (NaN/Infinity are refused), got null");
}

TEST(ReadVector, ExactAndWrappedShapes) {
  const json doc = json::parse(R"({"v": [1, 2, 3], "row": [[4, 5, 6]], "col": [[7], [8], [9]], "two": [1, 2]})");
  const JsonView root(doc, "v.json");
  EXPECT_EQ(ReadVector<3>(root.At("v")), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ReadVector<3>(root.At("row"), kWrapped), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(ReadVector<3>(root.At("col"), kWrapped), Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(ReadVectorN(root.At("two"), 2), Eigen::Vector2d(1, 2));
  EXPECT_EQ(ErrorOf([&] { ReadVector<3>(root.At("row")); }),
            "v.json: /row: expected a list of 3 numbers, got [[4,5,6]]");
  EXPECT_EQ(ErrorOf([&] { ReadVector<3>(root.At("two"), kWrapped); }),
            "v.json: /two: expected a list of 3 numbers, got [1,2]");
  EXPECT_EQ(ErrorOf([&] { ReadVector<3>(root.At("col")); }), "v.json: /col/0: expected a number, got array [7]");
  const json bad = json::parse(R"({"t": [0, "NaN", 0]})");
  EXPECT_EQ(ErrorOf([&] { ReadVector<3>(JsonView(bad, "ext.json").At("t")); }),
            "ext.json: /t/1: not a finite number (NaN/Infinity are refused), got \"NaN\"");
}

TEST(ReadMatrix, NestedRowsFlatListsAndWrongShapes) {
  const json doc = json::parse(R"({"K": [[1, 0, 3], [0, 2, 4], [0, 0, 1]], "flat": [1, 2, 3, 4, 5, 6, 7, 8, 9],
                                   "wrapped": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]]], "short": [[1, 0], [0, 1]],
                                   "row": [[1, 0, 0], [0, 1], [0, 0, 1]], "t": [1, 2, 3]})");
  const JsonView root(doc, "cal.json");
  Eigen::Matrix3d k;
  k << 1, 0, 3, 0, 2, 4, 0, 0, 1;
  EXPECT_EQ((ReadMatrix<3, 3>(root.At("K"))), k);
  Eigen::Matrix3d flat;
  flat << 1, 2, 3, 4, 5, 6, 7, 8, 9;  // row-major
  EXPECT_EQ((ReadMatrix<3, 3>(root.At("flat"), kWrapped)), flat);
  EXPECT_EQ((ReadMatrix<3, 3>(root.At("wrapped"), kWrapped)), Eigen::Matrix3d::Identity());
  const Eigen::Matrix<double, 3, 1> t = ReadMatrix<3, 1>(root.At("t"));  // a column from a plain list
  EXPECT_EQ(t, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ReadMatrixN(root.At("K"), 3, 3).rows(), 3);
  EXPECT_EQ(ErrorOf([&] { ReadMatrix<3, 3>(root.At("flat")); }),
            "cal.json: /flat: expected a 3×3 matrix (3 lists of 3 numbers), got [1,2,3,4,5,6,7,8,9]");
  EXPECT_EQ(ErrorOf([&] { ReadMatrix<3, 3>(root.At("short"), kWrapped); }),
            "cal.json: /short: expected a 3×3 matrix (3 lists of 3 numbers), got [[1,0],[0,1]]");
  EXPECT_EQ(ErrorOf([&] { ReadMatrix<3, 3>(root.At("row")); }),
            "cal.json: /row/1: expected a list of 3 numbers, got [0,1]");
  EXPECT_EQ(ErrorOf([&] { ReadMatrix<4, 1>(root.At("t")); }),
            "cal.json: /t: expected a list of 4 numbers, got [1,2,3]");
  const json nan = json::parse(R"({"R": [[1, 0, 0], [0, 1, 0], [0, 0, null]]})");
  EXPECT_EQ(ErrorOf([&] { ReadMatrix<3, 3>(JsonView(nan, "pose").At("R")); }),
            "pose: /R/2/2: not a finite number (NaN/Infinity are refused), got null");
}

TEST(ReadFlatNumbers, FlattensAnyNestingAndChecksTheCount) {
  const json doc = json::parse(R"({"body_pose": [[0.1, 0.2], [[0.3]]], "one": 4, "deep": [[[[[]]]]],
                                   "bad": [[0.1, "x"]]})");
  const JsonView root(doc, "p.json");
  EXPECT_EQ(ReadFlatNumbers(root.At("body_pose")), (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(ReadFlatNumbers(root.At("body_pose"), 3).size(), 3u);
  EXPECT_EQ(ReadFlatNumbers(root.At("one")), std::vector<double>{4});
  EXPECT_TRUE(ReadFlatNumbers(root.At("deep")).empty());
  EXPECT_EQ(ErrorOf([&] { ReadFlatNumbers(root.At("body_pose"), 63); }),
            "p.json: /body_pose: has 3 values, expected 63");
  EXPECT_EQ(ErrorOf([&] { ReadFlatNumbers(root.At("bad")); }), "p.json: /bad/0/1: expected a number, got string \"x\"");
}

TEST(FindNonFinite, NamesTheFirstNonFiniteValueByItsPointer) {
  json doc = json::parse(R"({"a": [1, 2.5, {"b": 3}], "c": null})");
  EXPECT_FALSE(FindNonFinite(doc).has_value());  // null is no number; integers are always finite
  doc["a"][2]["b/c"] = std::nan("");
  EXPECT_EQ(FindNonFinite(doc).value_or("(none)"), "/a/2/b~1c");
}

}  // namespace
}  // namespace hoi
