#include "hoi/synth/shapes.h"

#include <array>
#include <cmath>
#include <map>

#include "hoi/core/error.h"

namespace hoi::synth {

namespace {

using mesh::TriangleMesh;

// Builds a mesh from a (u, v) grid map, with `nu`×`nv` quads; wrap_u joins u = 1 to u = 0.
template <typename F>
TriangleMesh Grid(int nu, int nv, bool wrap_u, F&& position) {
  const int cols = wrap_u ? nu : nu + 1;
  const int rows = nv + 1;
  TriangleMesh m;
  m.vertices.resize(cols * rows, 3);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      m.vertices.row(j * cols + i) = position(static_cast<double>(i) / nu, static_cast<double>(j) / nv).transpose();
  m.faces.resize(2 * nu * nv, 3);
  int f = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int i1 = wrap_u ? (i + 1) % nu : i + 1;
      const int a = j * cols + i, b = j * cols + i1, c = (j + 1) * cols + i1, d = (j + 1) * cols + i;
      m.faces.row(f++) << a, b, c;
      m.faces.row(f++) << a, c, d;
    }
  return m;
}

// Merges vertices that coincide (to 1e-7 m) and drops the faces that become degenerate, so
// grids sewn along seams (box faces, caps, poles, the torus seam) form one closed,
// edge-manifold surface. Uncoloured meshes only (colours are added afterwards).
void Weld(TriangleMesh& m) {
  std::map<std::array<long long, 3>, int> index;
  std::vector<int> remap(m.NumVertices());
  std::vector<Eigen::Vector3d> kept;
  for (int i = 0; i < m.NumVertices(); ++i) {
    std::array<long long, 3> key;
    for (int k = 0; k < 3; ++k) key[k] = std::llround(m.vertices(i, k) * 1e7);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, static_cast<int>(kept.size())).first;
      kept.push_back(m.vertices.row(i).transpose());
    }
    remap[i] = it->second;
  }
  std::vector<Eigen::Vector3i> faces;
  for (int f = 0; f < m.NumFaces(); ++f) {
    const Eigen::Vector3i t(remap[m.faces(f, 0)], remap[m.faces(f, 1)], remap[m.faces(f, 2)]);
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) faces.push_back(t);
  }
  m.vertices.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = kept[i].transpose();
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.faces.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
}

void FlipFaces(TriangleMesh& m) {
  for (int f = 0; f < m.NumFaces(); ++f) std::swap(m.faces(f, 1), m.faces(f, 2));
}

// Orients faces outward: flips all when the signed volume is negative (closed parts).
void OrientOutward(TriangleMesh& m) {
  if (mesh::SignedVolume(m) < 0) FlipFaces(m);
}

// Hue (0..1), saturation, value → RGB in [0, 1].
Eigen::Vector3f Hsv(double h, double s, double v) {
  h = h - std::floor(h);
  const double c = v * s, x = c * (1 - std::fabs(std::fmod(h * 6.0, 2.0) - 1)), mm = v - c;
  double r = 0, g = 0, b = 0;
  const int k = static_cast<int>(h * 6.0) % 6;
  switch (k) {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  return {static_cast<float>(r + mm), static_cast<float>(g + mm), static_cast<float>(b + mm)};
}

void Colorize(TriangleMesh& m, Rng& rng, double size) {
  const double hue = rng.Uniform();
  const double hue2 = hue + rng.Uniform(0.15, 0.5);
  const double period = size * rng.Uniform(0.12, 0.3);
  const Eigen::Vector3d axis = rng.UnitVector();
  const Eigen::Vector3f c1 = Hsv(hue, rng.Uniform(0.5, 0.9), rng.Uniform(0.55, 0.95));
  const Eigen::Vector3f c2 = Hsv(hue2, rng.Uniform(0.4, 0.9), rng.Uniform(0.35, 0.9));
  m.colors.resize(m.NumVertices(), 3);
  for (int i = 0; i < m.NumVertices(); ++i) {
    const double t = m.vertices.row(i).dot(axis) / period;
    const double w = 0.5 + 0.5 * std::sin(2.0 * M_PI * t);
    const Eigen::Vector3f c = c1 * static_cast<float>(w) + c2 * static_cast<float>(1 - w);
    m.colors.row(i) = c.cwiseMax(0.f).cwiseMin(1.f).transpose();
  }
}

TriangleMesh Translated(TriangleMesh m, const Eigen::Vector3d& t) {
  m.vertices.rowwise() += t.transpose();
  return m;
}

}  // namespace

const char* ShapeName(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kCylinder:
      return "cylinder";
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kTorus:
      return "torus";
    case ShapeKind::kChair:
      return "chair";
    case ShapeKind::kBag:
      return "bag";
  }
  return "unknown";
}

const std::vector<ShapeKind>& AllShapeKinds() {
  static const std::vector<ShapeKind> kinds = {ShapeKind::kBox,   ShapeKind::kCylinder, ShapeKind::kSphere,
                                               ShapeKind::kTorus, ShapeKind::kChair,    ShapeKind::kBag};
  return kinds;
}

TriangleMesh Concatenate(const std::vector<TriangleMesh>& parts) {
  TriangleMesh out;
  int nv = 0, nf = 0;
  bool colors = true;
  for (const auto& p : parts) {
    nv += p.NumVertices();
    nf += p.NumFaces();
    colors = colors && p.HasColors();
  }
  out.vertices.resize(nv, 3);
  out.faces.resize(nf, 3);
  if (colors) out.colors.resize(nv, 3);
  int v = 0, f = 0;
  for (const auto& p : parts) {
    out.vertices.middleRows(v, p.NumVertices()) = p.vertices;
    if (colors) out.colors.middleRows(v, p.NumVertices()) = p.colors;
    out.faces.middleRows(f, p.NumFaces()) = p.faces.array() + v;
    v += p.NumVertices();
    f += p.NumFaces();
  }
  return out;
}

TriangleMesh MakeBox(const Eigen::Vector3d& extents, int n) {
  HOI_CHECK(extents.minCoeff() > 0 && n >= 1, "MakeBox: extents must be positive");
  const Eigen::Vector3d h = extents / 2;
  std::vector<TriangleMesh> faces;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      TriangleMesh g = Grid(n, n, false, [&](double u, double v) {
        Eigen::Vector3d p;
        p[axis] = sign * h[axis];
        p[a1] = (2 * u - 1) * h[a1];
        p[a2] = (2 * v - 1) * h[a2];
        return p;
      });
      // (a1, a2, axis) is right-handed: u × v points along +axis; flip for the -axis face.
      if (sign < 0) FlipFaces(g);
      faces.push_back(std::move(g));
    }
  }
  TriangleMesh m = Concatenate(faces);
  Weld(m);
  return m;
}

TriangleMesh MakeCylinder(double radius, double height, int segments, int rings) {
  HOI_CHECK(radius > 0 && height > 0, "MakeCylinder: radius and height must be positive");
  const double h = height / 2;
  TriangleMesh side = Grid(segments, rings, true, [&](double u, double v) {
    const double a = 2 * M_PI * u;
    return Eigen::Vector3d(radius * std::cos(a), -h + v * height, -radius * std::sin(a));
  });
  OrientOutward(side);  // side alone is open; fixed below by the caps' orientation check
  auto cap = [&](double y, bool top) {
    TriangleMesh c = Grid(segments, 3, true, [&](double u, double v) {
      const double a = 2 * M_PI * u;
      const double r = radius * (1.0 - v) + 1e-9 * v;
      return Eigen::Vector3d(r * std::cos(a), y, -r * std::sin(a));
    });
    // Normal of the first face; the top cap must face +y, the bottom -y.
    const Eigen::Vector3d p0 = c.vertices.row(c.faces(0, 0)), p1 = c.vertices.row(c.faces(0, 1)),
                          p2 = c.vertices.row(c.faces(0, 2));
    const double ny = (p1 - p0).cross(p2 - p0).y();
    if ((ny > 0) != top) FlipFaces(c);
    return c;
  };
  TriangleMesh m = Concatenate({side, cap(h, true), cap(-h, false)});
  Weld(m);
  OrientOutward(m);
  return m;
}

TriangleMesh MakeSphere(double radius, int segments, int stacks) {
  HOI_CHECK(radius > 0, "MakeSphere: radius must be positive");
  TriangleMesh m = Grid(segments, stacks, true, [&](double u, double v) {
    const double a = 2 * M_PI * u, b = M_PI * v;
    return Eigen::Vector3d(radius * std::sin(b) * std::cos(a), -radius * std::cos(b),
                           -radius * std::sin(b) * std::sin(a));
  });
  Weld(m);
  OrientOutward(m);
  return m;
}

TriangleMesh MakeTorus(double major, double minor, int segments, int sides) {
  HOI_CHECK(major > minor && minor > 0, "MakeTorus: need major > minor > 0");
  // Grid wraps in u only; the v seam is closed by duplicated vertices (closed geometrically).
  TriangleMesh m = Grid(segments, sides, true, [&](double u, double v) {
    const double a = 2 * M_PI * u, b = 2 * M_PI * v;
    const double r = major + minor * std::cos(b);
    return Eigen::Vector3d(r * std::cos(a), minor * std::sin(b), -r * std::sin(a));
  });
  Weld(m);
  OrientOutward(m);
  return m;
}

TriangleMesh MakeShape(ShapeKind kind, double size, Rng& rng, Eigen::Vector3d* anchor) {
  HOI_CHECK(size >= 0.05 && size <= 3.0, "MakeShape: size {} m out of range", size);
  TriangleMesh m;
  Eigen::Vector3d anchor_point = Eigen::Vector3d::Zero();
  switch (kind) {
    case ShapeKind::kBox: {
      Eigen::Vector3d e(rng.Uniform(0.5, 1.0), rng.Uniform(0.5, 1.0), rng.Uniform(0.5, 1.0));
      e *= size / e.maxCoeff();
      m = MakeBox(e, 6);
      break;
    }
    case ShapeKind::kCylinder: {
      const double aspect = rng.Uniform(0.4, 2.5);  // height / diameter
      double height = size, radius = size / (2 * aspect);
      if (aspect < 1) radius = size / 2, height = size * aspect;
      m = MakeCylinder(radius, height);
      break;
    }
    case ShapeKind::kSphere:
      m = MakeSphere(size / 2);
      break;
    case ShapeKind::kTorus: {
      const double ratio = rng.Uniform(0.12, 0.3);
      const double outer = size / 2;
      const double minor = outer * ratio / (1 + ratio);
      m = MakeTorus(outer - minor, minor);
      break;
    }
    case ShapeKind::kChair: {
      // Seat, four legs and a back; parts touch but do not overlap.
      const double s = size;
      const double seat_h = 0.5 * s, seat_w = 0.5 * s, seat_d = 0.5 * s, seat_t = 0.05 * s, leg = 0.05 * s;
      const double back_h = s - seat_h - seat_t;
      std::vector<TriangleMesh> parts;
      parts.push_back(Translated(MakeBox({seat_w, seat_t, seat_d}, 4), {0, seat_h + seat_t / 2, 0}));
      for (int sx = -1; sx <= 1; sx += 2)
        for (int sz = -1; sz <= 1; sz += 2)
          parts.push_back(Translated(MakeBox({leg, seat_h, leg}, 2),
                                     {sx * (seat_w - leg) / 2, seat_h / 2, sz * (seat_d - leg) / 2}));
      parts.push_back(
          Translated(MakeBox({seat_w, back_h, leg}, 4), {0, seat_h + seat_t + back_h / 2, -(seat_d - leg) / 2}));
      m = Concatenate(parts);
      anchor_point = Eigen::Vector3d(0, seat_h + seat_t, 0.08 * s);
      break;
    }
    case ShapeKind::kBag: {
      // A body and a handle loop above it (the handle dips into the body).
      const double body_h = 0.65 * size, body_w = size * rng.Uniform(0.6, 0.9), body_d = 0.3 * size;
      const double handle_r = 0.28 * size, tube = 0.035 * size;
      TriangleMesh body = MakeBox({body_w, body_h, body_d}, 5);
      TriangleMesh handle = MakeTorus(handle_r, tube, 32, 10);
      // Torus around y → around z (a vertical loop in the xy plane).
      for (int i = 0; i < handle.NumVertices(); ++i) {
        const Eigen::Vector3d p = handle.vertices.row(i);
        handle.vertices.row(i) = Eigen::Vector3d(p.x(), -p.z(), p.y()).transpose();
      }
      OrientOutward(handle);
      const double top = body_h / 2;
      handle = Translated(handle, {0, top + handle_r - 2 * tube, 0});
      m = Concatenate({body, handle});
      anchor_point = Eigen::Vector3d(0, top + 2 * handle_r - 2 * tube + tube, 0);
      break;
    }
  }
  Colorize(m, rng, size);
  // Re-centre on the bounding box.
  const Eigen::Vector3d lo = m.vertices.colwise().minCoeff(), hi = m.vertices.colwise().maxCoeff();
  const Eigen::Vector3d c = (lo + hi) / 2;
  m.vertices.rowwise() -= c.transpose();
  if (kind == ShapeKind::kChair || kind == ShapeKind::kBag) anchor_point -= c;
  // Exact size: the largest extent equals `size`.
  const double extent = (hi - lo).maxCoeff();
  m.vertices *= size / extent;
  anchor_point *= size / extent;
  if (anchor) *anchor = anchor_point;
  return m;
}

}  // namespace hoi::synth
