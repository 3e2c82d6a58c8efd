// Direct OBJ reader/writer. Why not assimp: its OBJ importer splits vertices per face corner
// (and with aiProcess_JoinIdenticalVertices rebuilds them in first-use order), so the file's
// vertex order is lost; libs/mesh/tests/assimp_obj_test.cc documents what it does.
// Here vertex i of the file is vertex i of the mesh, and "v x y z r g b" colours are kept.

#include <fmt/format.h>

#include <charconv>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/mesh/obj_text.h"
#include "mesh_io_internal.h"

namespace hoi::mesh::internal {

namespace {

inline bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

struct LineCursor {
  const char* p;
  const char* end;
  void SkipSpaces() {
    while (p < end && IsSpace(*p)) ++p;
  }
  bool AtEnd() {
    SkipSpaces();
    return p >= end;
  }
  // Next whitespace-separated token.
  std::string_view Token() {
    SkipSpaces();
    const char* b = p;
    while (p < end && !IsSpace(*p)) ++p;
    return {b, static_cast<std::size_t>(p - b)};
  }
};

bool ParseDouble(std::string_view tok, double* out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), *out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

}  // namespace

TriangleMesh ReadObj(const std::filesystem::path& path) {
  return ParseObj(ReadFileToString(path), path.filename().string());
}

TriangleMesh ParseObj(std::string_view text, const std::string& name) {
  std::vector<double> pos;
  std::vector<float> col;
  std::vector<int> tri;
  pos.reserve(text.size() / 16);
  tri.reserve(text.size() / 8);
  long long header_vertices = -1, header_triangles = -1;
  bool polygons = false;
  long long colored = 0, uncolored = 0, first_uncolored_line = 0, first_colored_line = 0;
  std::vector<int> corners;
  const char* p = text.data();
  const char* const end = p + text.size();
  long long line = 0;
  while (p < end) {
    ++line;
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    LineCursor cur{p, eol};
    p = eol + 1;
    const std::string_view key = cur.Token();
    if (key.empty()) continue;
    if (key[0] == '#') {
      // Open3D writes "# number of vertices: N" / "# number of triangles: M"; used to detect truncation.
      const std::string_view rest(cur.p, static_cast<std::size_t>(cur.end - cur.p));
      auto header_count = [&](std::string_view label, long long* out) {
        const auto at = rest.find(label);
        if (at == std::string_view::npos) return;
        const char* b = rest.data() + at + label.size();
        while (b < cur.end && IsSpace(*b)) ++b;
        long long v = 0;
        if (std::from_chars(b, cur.end, v).ec == std::errc()) *out = v;
      };
      header_count("number of vertices:", &header_vertices);
      header_count("number of triangles:", &header_triangles);
      continue;
    }
    if (key == "v") {
      double vals[7];
      int n = 0;
      while (!cur.AtEnd()) {
        const std::string_view tok = cur.Token();
        if (n == 7 || !ParseDouble(tok, &vals[n])) {
          HOI_THROW("{}:{}: malformed vertex line (bad number '{}')", name, line, tok);
        }
        ++n;
      }
      if (n == 3 || n == 4) {
        pos.insert(pos.end(), vals, vals + 3);
        if (uncolored++ == 0) first_uncolored_line = line;
      } else if (n == 6) {
        pos.insert(pos.end(), vals, vals + 3);
        for (int k = 3; k < 6; ++k) col.push_back(static_cast<float>(vals[k]));
        if (colored++ == 0) first_colored_line = line;
      } else {
        HOI_THROW("{}:{}: vertex line has {} numbers (expected 3, 4 or 6: x y z [r g b])", name, line, n);
      }
      continue;
    }
    if (key == "f") {
      corners.clear();
      const long long nv = static_cast<long long>(pos.size() / 3);
      while (!cur.AtEnd()) {
        const std::string_view tok = cur.Token();
        const std::size_t slash = tok.find('/');
        const std::string_view head = tok.substr(0, slash);
        long long idx = 0;
        const auto r = std::from_chars(head.data(), head.data() + head.size(), idx);
        if (r.ec != std::errc() || r.ptr != head.data() + head.size() || idx == 0) {
          HOI_THROW("{}:{}: malformed face corner '{}'", name, line, tok);
        }
        const long long resolved = idx > 0 ? idx - 1 : nv + idx;
        if (resolved < 0 || resolved >= nv) {
          HOI_THROW("{}:{}: face index {} out of range ({} vertices defined so far)", name, line, idx, nv);
        }
        corners.push_back(static_cast<int>(resolved));
      }
      if (corners.size() < 3) HOI_THROW("{}:{}: face has {} corners (needs at least 3)", name, line, corners.size());
      if (corners.size() > 3) polygons = true;
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        tri.push_back(corners[0]);
        tri.push_back(corners[k]);
        tri.push_back(corners[k + 1]);
      }
      continue;
    }
    // vt, vn, vp, o, g, s, usemtl, mtllib, l, p: not needed for a triangle mesh.
    if (key == "vt" || key == "vn" || key == "vp" || key == "o" || key == "g" || key == "s" || key == "usemtl" ||
        key == "mtllib" || key == "l" || key == "p") {
      continue;
    }
    HOI_THROW("{}:{}: unknown OBJ statement '{}'", name, line, key);
  }
  const long long nv = static_cast<long long>(pos.size() / 3);
  if (colored > 0 && uncolored > 0) {
    HOI_THROW("{}:{}: vertex without colour, but line {} has one (all or none must have r g b)", name,
              first_uncolored_line, first_colored_line);
  }
  if (header_vertices >= 0 && header_vertices != nv) {
    HOI_THROW("{}: header says {} vertices but the file has {} (truncated?)", name, header_vertices, nv);
  }
  const long long nt = static_cast<long long>(tri.size() / 3);
  if (header_triangles >= 0 && !polygons && header_triangles != nt) {
    HOI_THROW("{}: header says {} triangles but the file has {} (truncated?)", name, header_triangles, nt);
  }
  TriangleMesh m;
  m.vertices = Eigen::Map<const Points>(pos.data(), static_cast<Eigen::Index>(nv), 3);
  m.faces = Eigen::Map<const Faces>(tri.data(), static_cast<Eigen::Index>(nt), 3);
  if (colored > 0) m.colors = Eigen::Map<const Colors>(col.data(), static_cast<Eigen::Index>(nv), 3);
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    if (!m.vertices.row(i).allFinite()) HOI_THROW("{}: vertex {} is not finite", name, i + 1);
  }
  return m;
}

void WriteObj(const std::filesystem::path& path, const TriangleMesh& mesh) { WriteFileAtomic(path, FormatObj(mesh)); }

std::string FormatObj(const TriangleMesh& mesh) {
  fmt::memory_buffer out;
  out.reserve(static_cast<std::size_t>(mesh.NumVertices()) * 80 + static_cast<std::size_t>(mesh.NumFaces()) * 24);
  fmt::format_to(std::back_inserter(out), "# written by hoikit\n# number of vertices: {}\n# number of triangles: {}\n",
                 mesh.NumVertices(), mesh.NumFaces());
  const bool colored = mesh.HasColors();
  for (int i = 0; i < mesh.NumVertices(); ++i) {
    // "{}" is the shortest representation that reads back bit-exactly (doubles and floats).
    if (colored) {
      fmt::format_to(std::back_inserter(out), "v {} {} {} {} {} {}\n", mesh.vertices(i, 0), mesh.vertices(i, 1),
                     mesh.vertices(i, 2), mesh.colors(i, 0), mesh.colors(i, 1), mesh.colors(i, 2));
    } else {
      fmt::format_to(std::back_inserter(out), "v {} {} {}\n", mesh.vertices(i, 0), mesh.vertices(i, 1),
                     mesh.vertices(i, 2));
    }
  }
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    fmt::format_to(std::back_inserter(out), "f {} {} {}\n", mesh.faces(f, 0) + 1, mesh.faces(f, 1) + 1,
                   mesh.faces(f, 2) + 1);
  }
  return std::string(out.data(), out.size());
}

}  // namespace hoi::mesh::internal

namespace hoi::mesh {

TriangleMesh ParseObjText(std::string_view text, const std::string& name) { return internal::ParseObj(text, name); }

std::string FormatObjText(const TriangleMesh& mesh) {
  mesh.Validate("mesh");
  return internal::FormatObj(mesh);
}

}  // namespace hoi::mesh
