#pragma once
// Reading numbers out of JSON: finite scalars, fixed-size vectors and matrices (Eigen) and
// flattened number lists, each refusing wrong types, wrong sizes and NaN/Infinity with an
// hoi::Error that names the document (a file or what it is) and the value's JSON pointer:
//
//   const JsonView root(ReadJsonFile(file), file.string());
//   const Eigen::Matrix3d k = ReadMatrix<3, 3>(root.At("K"), JsonShape::kSingletonLists);
//   // throws "…/calibration.json: /K/1/2: not a finite number (NaN/Infinity are refused), got null"
//
// One set of readers for every module (camera files, SMPL-X parameters, boxes, poses,
// predictions): JSON has no NaN, and other tools spell it null, "NaN" or a bare NaN literal;
// all of them are refused here (the bare literal already by the parser).

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hoi {

// A JSON value and where it lies: `source` names the document (a file path, or what it is,
// e.g. "camera JSON"; may be empty) and pointer() is the value's RFC 6901 JSON pointer in it
// ("" for the document itself, "/K/0/2"). A view: the document must outlive it.
class JsonView {
 public:
  explicit JsonView(const nlohmann::json& value, std::string source = {}, std::string pointer = {});

  const nlohmann::json& json() const { return *value_; }
  const std::string& source() const { return source_; }
  const std::string& pointer() const { return pointer_; }

  // Where this value is, for messages: "source: /pointer", "source", "/pointer" or "JSON value".
  std::string Where() const;
  // Throws hoi::Error "<Where()>: <problem>".
  [[noreturn]] void Fail(std::string_view problem) const;

  // Whether this value is an object with `key`.
  bool Has(std::string_view key) const;
  // The member `key`; throws "<Where()>: missing key 'key'" when absent or this is no object.
  JsonView At(std::string_view key) const;
  // Element `index` of an array; throws when this is no array or too short.
  JsonView At(std::size_t index) const;

 private:
  const nlohmann::json* value_;
  std::string source_;
  std::string pointer_;
};

// How much list wrapping a reader accepts around its numbers.
enum class JsonShape {
  kExact,  // numbers exactly where the shape says: 1.5, [a, b, c], [[a, b, c], …]
  // Open3DHOI's writers wrap values in one-element lists: a scalar may be [x] or [[x]], a
  // vector [[a, b, c]] or [[a], [b], [c]], a matrix [[[…], […], […]]] or flat row-major.
  kSingletonLists,
};

// A finite number; throws for other types, null, "NaN"/"Infinity" strings and non-finite values.
double ReadFinite(const JsonView& v, JsonShape shape = JsonShape::kExact);

// Every number of `v` in document order, lists of any nesting flattened (a bare number gives
// one value); each must be finite. expected >= 0: throws "<where>: has n values, expected N"
// when the count differs.
std::vector<double> ReadFlatNumbers(const JsonView& v, int expected = -1);

// A list of exactly `n` finite numbers (shape: see JsonShape).
Eigen::VectorXd ReadVectorN(const JsonView& v, int n, JsonShape shape = JsonShape::kExact);
// A rows×cols matrix given as `rows` lists of `cols` finite numbers (kSingletonLists also
// accepts one flat row-major list of rows·cols numbers); cols == 1 also takes a plain list.
Eigen::MatrixXd ReadMatrixN(const JsonView& v, int rows, int cols, JsonShape shape = JsonShape::kExact);

template <int N>
Eigen::Matrix<double, N, 1> ReadVector(const JsonView& v, JsonShape shape = JsonShape::kExact) {
  static_assert(N > 0, "ReadVector<N>: use ReadVectorN for sizes known at run time");
  return ReadVectorN(v, N, shape);
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> ReadMatrix(const JsonView& v, JsonShape shape = JsonShape::kExact) {
  static_assert(Rows > 0 && Cols > 0, "ReadMatrix<R, C>: use ReadMatrixN for sizes known at run time");
  return ReadMatrixN(v, Rows, Cols, shape);
}

// The JSON pointer of the first non-finite floating-point number stored in `j` (a document
// built in memory may hold NaN; text never does), or an empty optional when all are finite.
std::optional<std::string> FindNonFinite(const nlohmann::json& j);

// Escapes a key for a JSON pointer ("~" → "~0", "/" → "~1").
std::string JsonPointerToken(std::string_view key);

}  // namespace hoi
