#include "hoi/core/json.h"

#include <fmt/format.h>

#include <cmath>

#include "hoi/core/error.h"

namespace hoi {

using nlohmann::json;

namespace {

// A short rendering of a value for messages (long arrays cut).
std::string Short(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// How other tools write a non-finite number in JSON.
bool SpellsNonFinite(const json& j) {
  if (j.is_null()) return true;
  if (!j.is_string()) return false;
  const std::string& s = j.get_ref<const std::string&>();
  for (const char* t : {"NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"}) {
    if (s == t) return true;
  }
  return false;
}

// `v` with one-element lists around it removed while they hold a single list or number
// (kSingletonLists); `keep_list` stops at the innermost list (vectors, matrices).
JsonView Unwrapped(const JsonView& v, JsonShape shape, bool keep_list) {
  if (shape != JsonShape::kSingletonLists) return v;
  JsonView out = v;
  while (out.json().is_array() && out.json().size() == 1) {
    const json& inner = out.json()[0];
    if (keep_list && !inner.is_array()) break;
    out = out.At(std::size_t{0});
  }
  return out;
}

void Flatten(const JsonView& v, std::vector<double>& out) {
  if (v.json().is_array()) {
    for (std::size_t i = 0; i < v.json().size(); ++i) Flatten(v.At(i), out);
  } else {
    out.push_back(ReadFinite(v));
  }
}

void FindNonFiniteIn(const json& j, const std::string& pointer, std::optional<std::string>& found) {
  if (found) return;
  if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>())) found = pointer;
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size() && !found; ++i) FindNonFiniteIn(j[i], fmt::format("{}/{}", pointer, i), found);
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end() && !found; ++it) {
      FindNonFiniteIn(it.value(), pointer + "/" + JsonPointerToken(it.key()), found);
    }
  }
}

}  // namespace

JsonView::JsonView(const nlohmann::json& value, std::string source, std::string pointer)
    : value_(&value), source_(std::move(source)), pointer_(std::move(pointer)) {}

std::string JsonView::Where() const {
  if (!source_.empty() && !pointer_.empty()) return source_ + ": " + pointer_;
  if (!source_.empty()) return source_;
  if (!pointer_.empty()) return pointer_;
  return "JSON value";
}

void JsonView::Fail(std::string_view problem) const { HOI_THROW("{}: {}", Where(), problem); }

bool JsonView::Has(std::string_view key) const { return value_->is_object() && value_->find(key) != value_->end(); }

JsonView JsonView::At(std::string_view key) const {
  if (!value_->is_object()) Fail(fmt::format("expected an object with key '{}', got {}", key, Short(*value_)));
  const auto it = value_->find(key);
  if (it == value_->end()) Fail(fmt::format("missing key '{}'", key));
  return JsonView(*it, source_, pointer_ + "/" + JsonPointerToken(key));
}

JsonView JsonView::At(std::size_t index) const {
  if (!value_->is_array() || index >= value_->size()) {
    Fail(fmt::format("expected a list with an element {}, got {}", index, Short(*value_)));
  }
  return JsonView((*value_)[index], source_, fmt::format("{}/{}", pointer_, index));
}

double ReadFinite(const JsonView& v_in, JsonShape shape) {
  const JsonView v = Unwrapped(v_in, shape, /*keep_list=*/false);
  const json& j = v.json();
  if (j.is_number()) {
    const double d = j.get<double>();
    if (!std::isfinite(d)) v.Fail(fmt::format("not a finite number (NaN/Infinity are refused), got {}", d));
    return d;
  }
  if (SpellsNonFinite(j)) v.Fail(fmt::format("not a finite number (NaN/Infinity are refused), got {}", Short(j)));
  v.Fail(fmt::format("expected a number, got {} {}", j.type_name(), Short(j)));
}

std::vector<double> ReadFlatNumbers(const JsonView& v, int expected) {
  std::vector<double> out;
  Flatten(v, out);
  if (expected >= 0 && static_cast<int>(out.size()) != expected) {
    v.Fail(fmt::format("has {} values, expected {}", out.size(), expected));
  }
  return out;
}

Eigen::VectorXd ReadVectorN(const JsonView& v_in, int n, JsonShape shape) {
  const JsonView v = Unwrapped(v_in, shape, /*keep_list=*/true);
  if (!v.json().is_array() || static_cast<int>(v.json().size()) != n) {
    v.Fail(fmt::format("expected a list of {} numbers, got {}", n, Short(v.json())));
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) out[i] = ReadFinite(v.At(static_cast<std::size_t>(i)), shape);
  return out;
}

Eigen::MatrixXd ReadMatrixN(const JsonView& v_in, int rows, int cols, JsonShape shape) {
  const JsonView v = Unwrapped(v_in, shape, /*keep_list=*/true);
  const json& j = v.json();
  Eigen::MatrixXd out(rows, cols);
  const bool nested = j.is_array() && static_cast<int>(j.size()) == rows && (j.empty() || j[0].is_array());
  if (nested) {
    for (int r = 0; r < rows; ++r) out.row(r) = ReadVectorN(v.At(static_cast<std::size_t>(r)), cols, shape).transpose();
    return out;
  }
  const bool flat =
      j.is_array() && static_cast<int>(j.size()) == rows * cols && (cols == 1 || shape == JsonShape::kSingletonLists);
  if (!flat && cols == 1) v.Fail(fmt::format("expected a list of {} numbers, got {}", rows, Short(j)));
  if (!flat) {
    v.Fail(fmt::format("expected a {}×{} matrix ({} lists of {} numbers), got {}", rows, cols, rows, cols, Short(j)));
  }
  for (int i = 0; i < rows * cols; ++i) out(i / cols, i % cols) = ReadFinite(v.At(static_cast<std::size_t>(i)), shape);
  return out;
}

std::optional<std::string> FindNonFinite(const json& j) {
  std::optional<std::string> found;
  FindNonFiniteIn(j, "", found);
  return found;
}

std::string JsonPointerToken(std::string_view key) {
  std::string out;
  out.reserve(key.size());
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace hoi
