#include "hoi/core/npz.h"

#include <zip.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/log.h"

namespace hoi {

namespace fs = std::filesystem;

namespace {
std::uint32_t Crc32(std::string_view data);
}  // namespace

int NpyTypeSize(NpyType type) {
  switch (type) {
    case NpyType::kBool:
    case NpyType::kInt8:
    case NpyType::kUInt8:
      return 1;
    case NpyType::kInt16:
    case NpyType::kUInt16:
      return 2;
    case NpyType::kInt32:
    case NpyType::kUInt32:
    case NpyType::kFloat32:
      return 4;
    case NpyType::kInt64:
    case NpyType::kUInt64:
    case NpyType::kFloat64:
      return 8;
  }
  return 0;
}

std::string NpyDescr(NpyType type) {
  switch (type) {
    case NpyType::kBool:
      return "|b1";
    case NpyType::kInt8:
      return "|i1";
    case NpyType::kUInt8:
      return "|u1";
    case NpyType::kInt16:
      return "<i2";
    case NpyType::kUInt16:
      return "<u2";
    case NpyType::kInt32:
      return "<i4";
    case NpyType::kUInt32:
      return "<u4";
    case NpyType::kInt64:
      return "<i8";
    case NpyType::kUInt64:
      return "<u8";
    case NpyType::kFloat32:
      return "<f4";
    case NpyType::kFloat64:
      return "<f8";
  }
  return "";
}

std::int64_t NpyArray::NumElements() const {
  std::int64_t n = 1;
  for (std::int64_t s : shape) n *= s;
  return n;
}

std::string NpyArray::ShapeString() const {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

namespace {

template <typename T>
T LoadLe(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename Out>
std::vector<Out> Convert(const NpyArray& a) {
  const std::int64_t n = a.NumElements();
  std::vector<Out> out(static_cast<std::size_t>(n));
  const std::uint8_t* p = a.data.data();
  const int sz = NpyTypeSize(a.type);
  for (std::int64_t i = 0; i < n; ++i, p += sz) {
    Out v{};
    switch (a.type) {
      case NpyType::kBool:
        v = static_cast<Out>(*p != 0);
        break;
      case NpyType::kInt8:
        v = static_cast<Out>(LoadLe<std::int8_t>(p));
        break;
      case NpyType::kUInt8:
        v = static_cast<Out>(LoadLe<std::uint8_t>(p));
        break;
      case NpyType::kInt16:
        v = static_cast<Out>(LoadLe<std::int16_t>(p));
        break;
      case NpyType::kUInt16:
        v = static_cast<Out>(LoadLe<std::uint16_t>(p));
        break;
      case NpyType::kInt32:
        v = static_cast<Out>(LoadLe<std::int32_t>(p));
        break;
      case NpyType::kUInt32:
        v = static_cast<Out>(LoadLe<std::uint32_t>(p));
        break;
      case NpyType::kInt64:
        v = static_cast<Out>(LoadLe<std::int64_t>(p));
        break;
      case NpyType::kUInt64:
        v = static_cast<Out>(LoadLe<std::uint64_t>(p));
        break;
      case NpyType::kFloat32:
        v = static_cast<Out>(LoadLe<float>(p));
        break;
      case NpyType::kFloat64:
        v = static_cast<Out>(LoadLe<double>(p));
        break;
    }
    out[static_cast<std::size_t>(i)] = v;
  }
  return out;
}

template <typename T>
NpyArray Make(NpyType type, std::vector<std::int64_t> shape, std::span<const T> values) {
  NpyArray a;
  a.type = type;
  a.shape = std::move(shape);
  HOI_CHECK(a.NumElements() == static_cast<std::int64_t>(values.size()), "NpyArray: shape {} needs {} values, got {}",
            a.ShapeString(), a.NumElements(), values.size());
  a.data.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

}  // namespace

std::vector<double> NpyArray::ToDoubles() const { return Convert<double>(*this); }
std::vector<std::int64_t> NpyArray::ToInt64s() const { return Convert<std::int64_t>(*this); }

NpyArray NpyArray::FromDoubles(std::vector<std::int64_t> shape, std::span<const double> values) {
  return Make(NpyType::kFloat64, std::move(shape), values);
}
NpyArray NpyArray::FromFloats(std::vector<std::int64_t> shape, std::span<const float> values) {
  return Make(NpyType::kFloat32, std::move(shape), values);
}
NpyArray NpyArray::FromInt64s(std::vector<std::int64_t> shape, std::span<const std::int64_t> values) {
  return Make(NpyType::kInt64, std::move(shape), values);
}
NpyArray NpyArray::FromInt32s(std::vector<std::int64_t> shape, std::span<const std::int32_t> values) {
  return Make(NpyType::kInt32, std::move(shape), values);
}
NpyArray NpyArray::FromUInt32s(std::vector<std::int64_t> shape, std::span<const std::uint32_t> values) {
  return Make(NpyType::kUInt32, std::move(shape), values);
}
NpyArray NpyArray::FromBools(std::vector<std::int64_t> shape, const std::vector<bool>& values) {
  std::vector<std::uint8_t> bytes(values.begin(), values.end());
  NpyArray a = Make(NpyType::kUInt8, std::move(shape), std::span<const std::uint8_t>(bytes));
  a.type = NpyType::kBool;
  return a;
}

// ---------------------------------------------------------------------------------------
// .npy parsing

namespace {

// Minimal parser of the Python-literal header dict: {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& what) : s_(text), what_(what) {}

  void Parse(std::string& descr, bool& fortran, std::vector<std::int64_t>& shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    Skip();
    Expect('{');
    while (true) {
      Skip();
      if (Peek() == '}') break;
      const std::string key = ParseString();
      Skip();
      Expect(':');
      Skip();
      if (key == "descr") {
        if (Peek() != '\'' && Peek() != '"') Fail("descr is not a simple type string (structured dtype)");
        descr = ParseString();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = ParseBool();
        have_fortran = true;
      } else if (key == "shape") {
        shape = ParseTuple();
        have_shape = true;
      } else {
        Fail("unexpected header key '" + key + "'");
      }
      Skip();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      Skip();
      if (Peek() == '}') break;
      Fail("expected ',' or '}'");
    }
    if (!have_descr || !have_fortran || !have_shape) Fail("header lacks descr, fortran_order or shape");
  }

 private:
  [[noreturn]] void Fail(const std::string& why) const {
    HOI_THROW("{}: malformed .npy header ({}) in \"{}\"", what_, why, std::string(s_));
  }
  char Peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void Skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n')) ++pos_;
  }
  void Expect(char c) {
    if (Peek() != c) Fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string ParseString() {
    const char q = Peek();
    if (q != '\'' && q != '"') Fail("expected a quoted string");
    ++pos_;
    const std::size_t end = s_.find(q, pos_);
    if (end == std::string_view::npos) Fail("unterminated string");
    std::string out(s_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return out;
  }
  bool ParseBool() {
    if (s_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (s_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    Fail("fortran_order is not True/False");
  }
  std::vector<std::int64_t> ParseTuple() {
    Expect('(');
    std::vector<std::int64_t> out;
    while (true) {
      Skip();
      if (Peek() == ')') {
        ++pos_;
        break;
      }
      std::size_t start = pos_;
      while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
      if (start == pos_) Fail("shape entry is not a non-negative integer");
      // Accept Python 2 long suffix.
      if (pos_ - start > 18) Fail("shape entry too large");
      const std::int64_t v = std::stoll(std::string(s_.substr(start, pos_ - start)));
      if (Peek() == 'L') ++pos_;
      out.push_back(v);
      Skip();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      Skip();
      if (Peek() == ')') {
        ++pos_;
        break;
      }
      Fail("expected ',' or ')' in shape");
    }
    return out;
  }

  std::string_view s_;
  const std::string& what_;
  std::size_t pos_ = 0;
};

bool ParseDescr(const std::string& descr, NpyType& type, bool& swap, bool& is_object) {
  is_object = false;
  swap = false;
  if (descr.size() < 2) return false;
  char order = descr[0];
  std::string rest = descr.substr(1);
  if (order != '<' && order != '>' && order != '|' && order != '=') {
    order = '=';
    rest = descr;
  }
  if (rest == "O" || rest == "O8" || rest == "O4") {
    is_object = true;
    return true;
  }
  static const std::pair<const char*, NpyType> kTable[] = {
      {"b1", NpyType::kBool},  {"?", NpyType::kBool},    {"i1", NpyType::kInt8},    {"u1", NpyType::kUInt8},
      {"i2", NpyType::kInt16}, {"u2", NpyType::kUInt16}, {"i4", NpyType::kInt32},   {"u4", NpyType::kUInt32},
      {"i8", NpyType::kInt64}, {"u8", NpyType::kUInt64}, {"f4", NpyType::kFloat32}, {"f8", NpyType::kFloat64}};
  for (const auto& [name, t] : kTable) {
    if (rest == name) {
      type = t;
      swap = order == '>' && NpyTypeSize(t) > 1;
      return true;
    }
  }
  return false;
}

}  // namespace

NpyParseResult ParseNpy(std::span<const std::uint8_t> bytes, const std::string& what) {
  static const std::uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0) {
    HOI_THROW("{}: not a .npy array (missing \\x93NUMPY magic, {} bytes)", what, bytes.size());
  }
  const int major = bytes[6];
  std::size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = LoadLe<std::uint16_t>(bytes.data() + 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) HOI_THROW("{}: truncated .npy header", what);
    header_len = LoadLe<std::uint32_t>(bytes.data() + 8);
    header_start = 12;
  } else {
    HOI_THROW("{}: unsupported .npy format version {}.{}", what, major, static_cast<int>(bytes[7]));
  }
  if (header_start + header_len > bytes.size()) HOI_THROW("{}: truncated .npy header", what);
  const std::string_view header(reinterpret_cast<const char*>(bytes.data() + header_start), header_len);
  std::string descr;
  bool fortran = false;
  std::vector<std::int64_t> shape;
  HeaderParser(header, what).Parse(descr, fortran, shape);

  NpyParseResult result;
  NpyType type{};
  bool swap = false;
  if (!ParseDescr(descr, type, swap, result.is_object)) HOI_THROW("{}: unsupported .npy dtype '{}'", what, descr);
  result.array.shape = shape;
  if (result.is_object) return result;
  result.array.type = type;
  const int sz = NpyTypeSize(type);
  const std::size_t data_start = header_start + header_len;
  const std::size_t present = bytes.size() - data_start;
  // Element count without overflow: stop as soon as the claimed data exceeds what is present.
  std::uint64_t need = static_cast<std::uint64_t>(sz);
  for (std::int64_t dim : shape) {
    if (dim != 0 && need > present / static_cast<std::uint64_t>(dim)) {
      HOI_THROW("{}: truncated .npy data: shape {} of '{}' needs more than the {} bytes present", what,
                result.array.ShapeString(), descr, present);
    }
    need *= static_cast<std::uint64_t>(dim);
  }
  const std::int64_t n = result.array.NumElements();
  if (present < need) {
    HOI_THROW("{}: truncated .npy data: shape {} of '{}' needs {} bytes, only {} present", what,
              result.array.ShapeString(), descr, need, present);
  }
  std::vector<std::uint8_t> data(bytes.begin() + data_start, bytes.begin() + data_start + need);
  if (swap) {
    for (std::size_t i = 0; i < data.size(); i += sz) std::reverse(data.begin() + i, data.begin() + i + sz);
  }
  if (fortran && shape.size() > 1) {
    // Transpose to C order: Fortran index has the first axis fastest.
    std::vector<std::uint8_t> c(data.size());
    const std::size_t dims = shape.size();
    std::vector<std::int64_t> idx(dims, 0), f_stride(dims, 1);
    for (std::size_t d = 1; d < dims; ++d) f_stride[d] = f_stride[d - 1] * shape[d - 1];
    for (std::int64_t ci = 0; ci < n; ++ci) {
      std::int64_t fi = 0;
      for (std::size_t d = 0; d < dims; ++d) fi += idx[d] * f_stride[d];
      std::memcpy(c.data() + ci * sz, data.data() + fi * sz, sz);
      for (std::size_t d = dims; d-- > 0;) {  // C order: last axis fastest
        if (++idx[d] < shape[d]) break;
        idx[d] = 0;
      }
    }
    data.swap(c);
  }
  result.array.data = std::move(data);
  return result;
}

std::string SerializeNpy(const NpyArray& array) {
  HOI_CHECK(static_cast<std::int64_t>(array.data.size()) == array.NumElements() * NpyTypeSize(array.type),
            "SerializeNpy: data size {} does not match shape {}", array.data.size(), array.ShapeString());
  std::string dict =
      "{'descr': '" + NpyDescr(array.type) + "', 'fortran_order': False, 'shape': " + array.ShapeString() + ", }";
  // Pad with spaces so that magic(6)+version(2)+len(2)+dict+'\n' is a multiple of 64.
  std::size_t total = 10 + dict.size() + 1;
  const std::size_t padded = (total + 63) / 64 * 64;
  dict.append(padded - total, ' ');
  dict.push_back('\n');
  HOI_CHECK(dict.size() <= 65535, "SerializeNpy: header too long");
  std::string out;
  out.reserve(10 + dict.size() + array.data.size());
  out.append("\x93NUMPY", 6);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(dict.size() & 0xff));
  out.push_back(static_cast<char>(dict.size() >> 8));
  out += dict;
  out.append(reinterpret_cast<const char*>(array.data.data()), array.data.size());
  return out;
}

NpyArray ReadNpy(const fs::path& path, std::uint64_t max_bytes) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) > max_bytes + 65536 + 12) {
    HOI_THROW("{}: .npy file of {} bytes is over the limit of {} bytes of data", path.string(), fs::file_size(path, ec),
              max_bytes);
  }
  const std::vector<std::uint8_t> bytes = ReadFileToBytes(path);
  NpyParseResult r = ParseNpy(bytes, path.string());
  if (r.is_object) HOI_THROW("{}: holds pickled Python objects (dtype |O), which are not read", path.string());
  return std::move(r.array);
}

void WriteNpy(const fs::path& path, const NpyArray& array) { WriteFileAtomic(path, SerializeNpy(array)); }

// ---------------------------------------------------------------------------------------
// .npz reading (libzip)

NpzFile NpzFile::Read(const fs::path& path, std::uint64_t max_entry_bytes) {
  const std::string file = path.string();
  std::vector<std::uint8_t> bytes;
  {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) HOI_THROW("{}: file not found (or not a regular file)", file);
    std::FILE* fp = std::fopen(file.c_str(), "rb");
    if (fp == nullptr) HOI_THROW("{}: cannot open for reading: {}", file, std::strerror(errno));
    bytes.resize(fs::file_size(path, ec));
    const std::size_t got = bytes.empty() ? 0 : std::fread(bytes.data(), 1, bytes.size(), fp);
    std::fclose(fp);
    if (got != bytes.size()) HOI_THROW("{}: read error", file);
  }
  return ReadBytes(bytes, path, max_entry_bytes);
}

NpzFile NpzFile::ReadBytes(std::span<const std::uint8_t> bytes, const fs::path& path, std::uint64_t max_entry_bytes) {
  const std::string file = path.string();
  const bool looks_like_zip = bytes.size() >= 4 && bytes[0] == 'P' && bytes[1] == 'K' && bytes[2] == 3 && bytes[3] == 4;
  if (bytes.size() < 4 || (bytes[0] != 'P' || bytes[1] != 'K')) {
    HOI_THROW("{}: not a zip archive (an .npz file is a zip of .npy entries)", file);
  }
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* src = zip_source_buffer_create(bytes.empty() ? nullptr : bytes.data(), bytes.size(), 0, &error);
  if (src == nullptr) {
    const std::string msg = zip_error_strerror(&error);
    zip_error_fini(&error);
    HOI_THROW("{}: cannot open archive: {}", file, msg);
  }
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY, &error);
  if (za == nullptr) {
    const int code = zip_error_code_zip(&error);
    const std::string msg = zip_error_strerror(&error);
    zip_error_fini(&error);
    zip_source_free(src);
    if (looks_like_zip &&
        (code == ZIP_ER_NOZIP || code == ZIP_ER_INCONS || code == ZIP_ER_READ || code == ZIP_ER_SEEK)) {
      HOI_THROW("{}: truncated or corrupt zip archive ({})", file, msg);
    }
    if (code == ZIP_ER_NOZIP) HOI_THROW("{}: not a zip archive ({})", file, msg);
    HOI_THROW("{}: cannot open zip archive: {}", file, msg);
  }
  zip_error_fini(&error);
  std::unique_ptr<zip_t, void (*)(zip_t*)> guard(za, [](zip_t* z) { zip_discard(z); });

  NpzFile out;
  out.path_ = path;
  const zip_int64_t count = zip_get_num_entries(za, 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za, static_cast<zip_uint64_t>(i), 0, &st) != 0) {
      HOI_THROW("{}: corrupt zip entry {}: {}", file, i, zip_strerror(za));
    }
    std::string name = st.name ? st.name : "";
    if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".npy") == 0) name.resize(name.size() - 4);
    const std::string what = fmt::format("{}: key '{}'", file, name);
    HOI_CHECK((st.valid & ZIP_STAT_SIZE) != 0, "{}: entry has no size", what);
    // Claimed sizes are checked before allocating: the limit, and what the stored bytes can
    // hold (deflate expands at most 1032:1).
    if (st.size > max_entry_bytes) {
      HOI_THROW("{}: entry claims {} bytes, over the limit of {} bytes", what, st.size, max_entry_bytes);
    }
    if ((st.valid & ZIP_STAT_COMP_SIZE) != 0) {
      const std::uint64_t most = st.comp_method == ZIP_CM_STORE ? st.comp_size : st.comp_size * 1032 + 1024;
      if (st.comp_size > bytes.size() || st.size > most) {
        HOI_THROW("{}: entry claims {} bytes from {} stored bytes in a {}-byte archive: corrupt", what, st.size,
                  st.comp_size, bytes.size());
      }
    }
    zip_file_t* zf = zip_fopen_index(za, static_cast<zip_uint64_t>(i), 0);
    if (zf == nullptr) HOI_THROW("{}: cannot read entry: {}", what, zip_strerror(za));
    std::vector<std::uint8_t> data(st.size);
    zip_uint64_t got = 0;
    while (got < st.size) {
      const zip_int64_t n = zip_fread(zf, data.data() + got, st.size - got);
      if (n <= 0) break;
      got += static_cast<zip_uint64_t>(n);
    }
    std::string ferr = zip_error_strerror(zip_file_get_error(zf));
    const bool read_ok = got == st.size && zip_error_code_zip(zip_file_get_error(zf)) == ZIP_ER_OK;
    zip_fclose(zf);
    if (!read_ok) {
      HOI_THROW("{}: truncated or corrupt entry ({} of {} bytes read: {})", what, got, st.size, ferr);
    }
    if ((st.valid & ZIP_STAT_CRC) != 0) {
      const std::uint32_t crc = Crc32(std::string_view(reinterpret_cast<const char*>(data.data()), data.size()));
      if (crc != st.crc) {
        HOI_THROW("{}: CRC-32 mismatch (archive says {:08x}, data has {:08x}): corrupt entry", what, st.crc, crc);
      }
    }
    NpyParseResult r = ParseNpy(data, what);
    if (r.is_object) {
      spdlog::debug("{}: skipping pickled object array", what);
      out.skipped_.push_back(name);
      continue;
    }
    out.arrays_[name] = std::move(r.array);
  }
  if (!out.skipped_.empty()) {
    std::string keys;
    for (const auto& k : out.skipped_) keys += (keys.empty() ? "" : ", ") + k;
    spdlog::info("{}: skipped object arrays (pickled, not needed): {}", file, keys);
  }
  return out;
}

NpzFile NpzFile::FromArrays(std::map<std::string, NpyArray> arrays, const fs::path& label) {
  NpzFile out;
  out.path_ = label;
  out.arrays_ = std::move(arrays);
  return out;
}

const NpyArray& NpzFile::Get(const std::string& key) const {
  auto it = arrays_.find(key);
  if (it == arrays_.end()) {
    if (std::find(skipped_.begin(), skipped_.end(), key) != skipped_.end()) {
      HOI_THROW("{}: key '{}' holds pickled Python objects, which are not read", path_.string(), key);
    }
    HOI_THROW("{}: missing key '{}'", path_.string(), key);
  }
  return it->second;
}

const NpyArray& NpzFile::Get(const std::string& key, const std::vector<std::int64_t>& expected) const {
  const NpyArray& a = Get(key);
  bool ok = a.shape.size() == expected.size();
  for (std::size_t i = 0; ok && i < expected.size(); ++i) ok = expected[i] < 0 || expected[i] == a.shape[i];
  if (!ok) {
    std::string e = "(";
    for (std::size_t i = 0; i < expected.size(); ++i) {
      if (i) e += ", ";
      e += expected[i] < 0 ? std::string("any") : std::to_string(expected[i]);
    }
    if (expected.size() == 1) e += ",";
    e += ")";
    HOI_THROW("{}: key '{}' has shape {}, expected {}", path_.string(), key, a.ShapeString(), e);
  }
  return a;
}

std::vector<std::string> NpzFile::Keys() const {
  std::vector<std::string> keys;
  for (const auto& [k, v] : arrays_) keys.push_back(k);
  return keys;
}

// ---------------------------------------------------------------------------------------
// .npz writing (hand-written: stored entries, deterministic)

namespace {

std::uint32_t Crc32(std::string_view data) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char ch : data) crc = table[(crc ^ ch) & 0xff] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

void Put16(std::string& s, std::uint32_t v) {
  s.push_back(static_cast<char>(v & 0xff));
  s.push_back(static_cast<char>((v >> 8) & 0xff));
}
void Put32(std::string& s, std::uint32_t v) {
  Put16(s, v & 0xffff);
  Put16(s, v >> 16);
}

}  // namespace

namespace {

std::string SerializeNpzDeflate(const std::vector<std::pair<std::string, NpyArray>>& arrays) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* src = zip_source_buffer_create(nullptr, 0, 0, &error);
  HOI_CHECK(src != nullptr, "WriteNpz: cannot create a buffer: {}", zip_error_strerror(&error));
  zip_source_keep(src);
  std::unique_ptr<zip_source_t, void (*)(zip_source_t*)> src_guard(src, [](zip_source_t* s) { zip_source_free(s); });
  zip_t* za = zip_open_from_source(src, ZIP_TRUNCATE, &error);
  if (za == nullptr) {
    const std::string msg = zip_error_strerror(&error);
    zip_error_fini(&error);
    HOI_THROW("WriteNpz: cannot start an archive: {}", msg);
  }
  zip_error_fini(&error);
  std::vector<std::string> payloads;
  payloads.reserve(arrays.size());
  for (const auto& [key, array] : arrays) {
    payloads.push_back(SerializeNpy(array));
    const std::string name = key + ".npy";
    zip_source_t* s = zip_source_buffer(za, payloads.back().data(), payloads.back().size(), 0);
    zip_int64_t idx = s ? zip_file_add(za, name.c_str(), s, ZIP_FL_OVERWRITE) : -1;
    if (idx < 0) {
      if (s) zip_source_free(s);
      const std::string msg = zip_strerror(za);
      zip_discard(za);
      HOI_THROW("WriteNpz: cannot add key '{}': {}", key, msg);
    }
    if (zip_set_file_compression(za, static_cast<zip_uint64_t>(idx), ZIP_CM_DEFLATE, 1) != 0 ||
        zip_file_set_dostime(za, static_cast<zip_uint64_t>(idx), 0, (1 << 5) | 1, 0) != 0) {
      const std::string msg = zip_strerror(za);
      zip_discard(za);
      HOI_THROW("WriteNpz: cannot set up key '{}': {}", key, msg);
    }
  }
  if (zip_close(za) != 0) {
    const std::string msg = zip_strerror(za);
    zip_discard(za);
    HOI_THROW("WriteNpz: cannot finish the archive: {}", msg);
  }
  std::string out;
  if (zip_source_open(src) != 0) HOI_THROW("WriteNpz: cannot read back the archive");
  zip_source_seek(src, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(src);
  zip_source_seek(src, 0, SEEK_SET);
  out.resize(static_cast<std::size_t>(std::max<zip_int64_t>(size, 0)));
  const zip_int64_t got = zip_source_read(src, out.data(), out.size());
  zip_source_close(src);
  HOI_CHECK(got == size, "WriteNpz: read back {} of {} bytes", got, size);
  return out;
}

}  // namespace

std::string SerializeNpz(const std::vector<std::pair<std::string, NpyArray>>& arrays, NpzCompression compression) {
  if (compression == NpzCompression::kDeflate) return SerializeNpzDeflate(arrays);
  constexpr std::uint32_t kDosTime = 0;                        // 00:00:00
  constexpr std::uint32_t kDosDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01
  std::string out, central;
  for (const auto& [key, array] : arrays) {
    HOI_CHECK(!key.empty(), "WriteNpz: empty key");
    const std::string name = key + ".npy";
    const std::string payload = SerializeNpy(array);
    HOI_CHECK(payload.size() < 0xFFFFFFFFull && out.size() < 0xFFFFFFFFull - payload.size(),
              "WriteNpz: key '{}' too large for a zip without zip64", key);
    const std::uint32_t crc = Crc32(payload);
    const std::uint32_t offset = static_cast<std::uint32_t>(out.size());
    Put32(out, 0x04034b50);
    Put16(out, 20);  // version needed
    Put16(out, 0);   // flags
    Put16(out, 0);   // stored
    Put16(out, kDosTime);
    Put16(out, kDosDate);
    Put32(out, crc);
    Put32(out, static_cast<std::uint32_t>(payload.size()));
    Put32(out, static_cast<std::uint32_t>(payload.size()));
    Put16(out, static_cast<std::uint32_t>(name.size()));
    Put16(out, 0);
    out += name;
    out += payload;

    Put32(central, 0x02014b50);
    Put16(central, (3 << 8) | 20);  // made by: unix, 2.0
    Put16(central, 20);
    Put16(central, 0);
    Put16(central, 0);
    Put16(central, kDosTime);
    Put16(central, kDosDate);
    Put32(central, crc);
    Put32(central, static_cast<std::uint32_t>(payload.size()));
    Put32(central, static_cast<std::uint32_t>(payload.size()));
    Put16(central, static_cast<std::uint32_t>(name.size()));
    Put16(central, 0);            // extra
    Put16(central, 0);            // comment
    Put16(central, 0);            // disk
    Put16(central, 0);            // internal attributes
    Put32(central, 0600u << 16);  // external attributes: rw-------
    Put32(central, offset);
    central += name;
  }
  HOI_CHECK(arrays.size() < 0xFFFF, "WriteNpz: too many entries");
  const std::uint32_t cd_offset = static_cast<std::uint32_t>(out.size());
  out += central;
  Put32(out, 0x06054b50);
  Put16(out, 0);
  Put16(out, 0);
  Put16(out, static_cast<std::uint32_t>(arrays.size()));
  Put16(out, static_cast<std::uint32_t>(arrays.size()));
  Put32(out, static_cast<std::uint32_t>(central.size()));
  Put32(out, cd_offset);
  Put16(out, 0);
  return out;
}

void WriteNpz(const fs::path& path, const std::vector<std::pair<std::string, NpyArray>>& arrays,
              NpzCompression compression) {
  WriteFileAtomic(path, SerializeNpz(arrays, compression));
}

}  // namespace hoi
