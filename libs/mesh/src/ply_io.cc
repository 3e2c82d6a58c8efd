// PLY reader (ascii, binary little/big endian) and binary little-endian writer.
// Vertex colours are read from uchar (divided by 255) or float properties named
// red/green/blue (also r/g/b, diffuse_red/...); written as float so a round trip is exact.

#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "mesh_io_internal.h"

namespace hoi::mesh::internal {

namespace {

enum class Type { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

int TypeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUInt8:
      return 1;
    case Type::kInt16:
    case Type::kUInt16:
      return 2;
    case Type::kInt32:
    case Type::kUInt32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

bool IsIntegerType(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

bool ParseType(const std::string& s, Type* t) {
  if (s == "char" || s == "int8")
    *t = Type::kInt8;
  else if (s == "uchar" || s == "uint8")
    *t = Type::kUInt8;
  else if (s == "short" || s == "int16")
    *t = Type::kInt16;
  else if (s == "ushort" || s == "uint16")
    *t = Type::kUInt16;
  else if (s == "int" || s == "int32")
    *t = Type::kInt32;
  else if (s == "uint" || s == "uint32")
    *t = Type::kUInt32;
  else if (s == "float" || s == "float32")
    *t = Type::kFloat32;
  else if (s == "double" || s == "float64")
    *t = Type::kFloat64;
  else
    return false;
  return true;
}

struct Property {
  std::string name;
  Type type = Type::kFloat32;
  bool is_list = false;
  Type count_type = Type::kUInt8;
};

struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> properties;
};

enum class Format { kAscii, kBinaryLE, kBinaryBE };

// Sequential value source over the body, binary or ascii.
class Reader {
 public:
  Reader(const std::string& name, const std::string& data, std::size_t offset, Format format)
      : name_(name), data_(data), pos_(offset), format_(format) {}

  double Read(Type t, const Element& e, long long row) {
    if (format_ == Format::kAscii) return ReadAscii(e, row);
    const int size = TypeSize(t);
    if (pos_ + static_cast<std::size_t>(size) > data_.size()) {
      HOI_THROW("{}: truncated in element '{}' (row {} of {})", name_, e.name, row, e.count);
    }
    unsigned char buf[8];
    std::memcpy(buf, data_.data() + pos_, static_cast<std::size_t>(size));
    pos_ += static_cast<std::size_t>(size);
    const bool swap = (format_ == Format::kBinaryBE) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(buf, buf + size);
    switch (t) {
      case Type::kInt8: {
        std::int8_t v;
        std::memcpy(&v, buf, 1);
        return v;
      }
      case Type::kUInt8: {
        std::uint8_t v;
        std::memcpy(&v, buf, 1);
        return v;
      }
      case Type::kInt16: {
        std::int16_t v;
        std::memcpy(&v, buf, 2);
        return v;
      }
      case Type::kUInt16: {
        std::uint16_t v;
        std::memcpy(&v, buf, 2);
        return v;
      }
      case Type::kInt32: {
        std::int32_t v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::kUInt32: {
        std::uint32_t v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::kFloat32: {
        float v;
        std::memcpy(&v, buf, 4);
        return v;
      }
      case Type::kFloat64: {
        double v;
        std::memcpy(&v, buf, 8);
        return v;
      }
    }
    return 0;
  }

 private:
  double ReadAscii(const Element& e, long long row) {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) HOI_THROW("{}: truncated in element '{}' (row {} of {})", name_, e.name, row, e.count);
    std::size_t b = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    const char* first = data_.data() + b;
    if (*first == '+') ++first;
    double v = 0;
    const auto r = std::from_chars(first, data_.data() + pos_, v);
    if (r.ec != std::errc() || r.ptr != data_.data() + pos_) {
      HOI_THROW("{}: malformed number '{}' in element '{}' row {}", name_, data_.substr(b, pos_ - b), e.name, row);
    }
    return v;
  }

  const std::string& name_;
  const std::string& data_;
  std::size_t pos_;
  Format format_;
};

}  // namespace

TriangleMesh ReadPly(const std::filesystem::path& path) {
  const std::string data = ReadFileToString(path);
  const std::string name = path.filename().string();
  if (data.rfind("ply", 0) != 0) HOI_THROW("{}: not a PLY file (missing 'ply' magic)", name);
  const std::size_t header_end = data.find("end_header");
  if (header_end == std::string::npos) HOI_THROW("{}: truncated PLY header (no end_header)", name);
  std::size_t body = data.find('\n', header_end);
  if (body == std::string::npos) HOI_THROW("{}: truncated after end_header", name);
  ++body;
  std::istringstream header(data.substr(0, header_end));
  std::string line;
  Format format = Format::kAscii;
  bool have_format = false;
  std::vector<Element> elements;
  int line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key.empty() || key == "ply" || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii")
        format = Format::kAscii;
      else if (f == "binary_little_endian")
        format = Format::kBinaryLE;
      else if (f == "binary_big_endian")
        format = Format::kBinaryBE;
      else
        HOI_THROW("{}:{}: unknown PLY format '{}'", name, line_no, f);
      have_format = true;
    } else if (key == "element") {
      Element e;
      if (!(ls >> e.name >> e.count) || e.count < 0) HOI_THROW("{}:{}: malformed element line", name, line_no);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) HOI_THROW("{}:{}: property before any element", name, line_no);
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        if (!ParseType(ct, &p.count_type) || !ParseType(it, &p.type) || p.name.empty()) {
          HOI_THROW("{}:{}: malformed list property", name, line_no);
        }
        p.is_list = true;
      } else {
        ls >> p.name;
        if (!ParseType(t, &p.type) || p.name.empty()) HOI_THROW("{}:{}: unknown property type '{}'", name, line_no, t);
      }
      elements.back().properties.push_back(p);
    } else {
      HOI_THROW("{}:{}: unknown header keyword '{}'", name, line_no, key);
    }
  }
  if (!have_format) HOI_THROW("{}: PLY header has no format line", name);

  Reader reader(name, data, body, format);
  TriangleMesh m;
  std::vector<int> tri;
  bool have_vertices = false;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
      for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
        const std::string& n = e.properties[k].name;
        if (e.properties[k].is_list) continue;
        if (n == "x")
          ix = k;
        else if (n == "y")
          iy = k;
        else if (n == "z")
          iz = k;
        else if (n == "red" || n == "r" || n == "diffuse_red")
          ir = k;
        else if (n == "green" || n == "g" || n == "diffuse_green")
          ig = k;
        else if (n == "blue" || n == "b" || n == "diffuse_blue")
          ib = k;
      }
      if (ix < 0 || iy < 0 || iz < 0) HOI_THROW("{}: vertex element lacks x, y or z", name);
      const bool colored = ir >= 0 && ig >= 0 && ib >= 0;
      m.vertices.resize(e.count, 3);
      if (colored) m.colors.resize(e.count, 3);
      std::vector<double> vals(e.properties.size());
      for (long long row = 0; row < e.count; ++row) {
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const Property& p = e.properties[k];
          if (p.is_list) {
            const long long n = static_cast<long long>(reader.Read(p.count_type, e, row));
            for (long long j = 0; j < n; ++j) reader.Read(p.type, e, row);
            continue;
          }
          vals[k] = reader.Read(p.type, e, row);
        }
        m.vertices.row(row) << vals[ix], vals[iy], vals[iz];
        if (colored) {
          const int idx[3] = {ir, ig, ib};
          for (int c = 0; c < 3; ++c) {
            const Property& p = e.properties[idx[c]];
            const double v = vals[idx[c]];
            m.colors(row, c) = static_cast<float>(IsIntegerType(p.type) ? v / 255.0 : v);
          }
        }
      }
      have_vertices = true;
    } else if (e.name == "face") {
      int il = -1;
      for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
        const Property& p = e.properties[k];
        if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) il = k;
      }
      if (il < 0) HOI_THROW("{}: face element lacks a vertex_indices list", name);
      tri.reserve(static_cast<std::size_t>(e.count) * 3);
      std::vector<int> corners;
      for (long long row = 0; row < e.count; ++row) {
        for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
          const Property& p = e.properties[k];
          if (!p.is_list) {
            reader.Read(p.type, e, row);
            continue;
          }
          const long long n = static_cast<long long>(reader.Read(p.count_type, e, row));
          if (k != il) {
            for (long long j = 0; j < n; ++j) reader.Read(p.type, e, row);
            continue;
          }
          if (n < 3) HOI_THROW("{}: face {} has {} corners (needs at least 3)", name, row, n);
          corners.resize(static_cast<std::size_t>(n));
          for (long long j = 0; j < n; ++j) corners[j] = static_cast<int>(reader.Read(p.type, e, row));
          for (long long j = 1; j + 1 < n; ++j) {
            tri.push_back(corners[0]);
            tri.push_back(corners[j]);
            tri.push_back(corners[j + 1]);
          }
        }
      }
    } else {
      for (long long row = 0; row < e.count; ++row) {
        for (const Property& p : e.properties) {
          if (p.is_list) {
            const long long n = static_cast<long long>(reader.Read(p.count_type, e, row));
            for (long long j = 0; j < n; ++j) reader.Read(p.type, e, row);
          } else {
            reader.Read(p.type, e, row);
          }
        }
      }
    }
  }
  if (!have_vertices) HOI_THROW("{}: PLY file has no vertex element", name);
  const Eigen::Index nt = static_cast<Eigen::Index>(tri.size() / 3);
  m.faces = Eigen::Map<const Faces>(tri.data(), nt, 3);
  const int nv = m.NumVertices();
  for (Eigen::Index f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) {
      if (m.faces(f, k) < 0 || m.faces(f, k) >= nv) {
        HOI_THROW("{}: face {} has vertex index {} out of range ({} vertices)", name, f, m.faces(f, k), nv);
      }
    }
  }
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    if (!m.vertices.row(i).allFinite()) HOI_THROW("{}: vertex {} is not finite", name, i);
  }
  return m;
}

void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh) {
  static_assert(std::endian::native == std::endian::little, "WritePly assumes a little-endian host");
  const bool colored = mesh.HasColors();
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by hoikit\n";
  out += "element vertex " + std::to_string(mesh.NumVertices()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  if (colored) out += "property float red\nproperty float green\nproperty float blue\n";
  out += "element face " + std::to_string(mesh.NumFaces()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  const std::size_t header = out.size();
  const std::size_t vsize = 24 + (colored ? 12 : 0);
  out.resize(header + vsize * static_cast<std::size_t>(mesh.NumVertices()) +
             13 * static_cast<std::size_t>(mesh.NumFaces()));
  char* p = out.data() + header;
  for (int i = 0; i < mesh.NumVertices(); ++i) {
    const double v[3] = {mesh.vertices(i, 0), mesh.vertices(i, 1), mesh.vertices(i, 2)};
    std::memcpy(p, v, 24);
    p += 24;
    if (colored) {
      const float c[3] = {mesh.colors(i, 0), mesh.colors(i, 1), mesh.colors(i, 2)};
      std::memcpy(p, c, 12);
      p += 12;
    }
  }
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    *p++ = 3;
    const std::int32_t idx[3] = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    std::memcpy(p, idx, 12);
    p += 12;
  }
  WriteFileAtomic(path, out);
}

}  // namespace hoi::mesh::internal
