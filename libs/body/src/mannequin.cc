// The procedural mannequin: a smooth implicit field around the real SMPL-X skeleton,
// polygonised with surface nets, then skinned and rigged in the SMPL-X .npz layout.

#include "hoi/body/mannequin.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/npz.h"

namespace hoi::body {

namespace {

using Eigen::Vector3d;

// ---------------------------------------------------------------- skeleton (metres, T-pose)
// Designed for a 1.72 m body with the pelvis near y = -0.35 and the floor at y = -1.30, like
// SMPL-X. +x = body's left, +y up, +z forward. Index = SMPL-X joint index.
struct Skeleton {
  std::array<Vector3d, kNumJoints> joints;
  // Per joint the bone it drives (skinning): segment start/end.
  std::array<Vector3d, kNumJoints> bone_a, bone_b;
  std::array<bool, kNumJoints> skinned;
  double floor_y = -1.30;
  double top_y = 0.42;
};

Skeleton MakeSkeleton() {
  Skeleton s;
  auto& J = s.joints;
  auto mirror = [](const Vector3d& v) { return Vector3d(-v.x(), v.y(), v.z()); };
  J[0] = {0.0, -0.35, 0.0};
  J[1] = {0.09, -0.42, -0.005};
  J[3] = {0.0, -0.24, -0.015};
  J[4] = {0.10, -0.81, 0.01};
  J[6] = {0.0, -0.11, -0.01};
  J[7] = {0.11, -1.21, -0.025};
  J[9] = {0.0, -0.05, 0.0};
  J[10] = {0.12, -1.27, 0.10};
  J[12] = {0.0, 0.17, -0.015};
  J[13] = {0.07, 0.09, -0.01};
  J[15] = {0.0, 0.255, 0.0};
  J[16] = {0.18, 0.11, -0.015};
  J[18] = {0.445, 0.11, -0.025};
  J[20] = {0.695, 0.11, -0.02};
  J[22] = {0.0, 0.245, 0.03};
  J[23] = {0.032, 0.335, 0.075};
  // Fingers (left): index, middle, pinky, ring, thumb; joints 25..39.
  const double base_x = 0.79;
  const std::array<double, 4> finger_z = {0.024, 0.007, -0.027, -0.010};  // index, middle, pinky, ring
  const std::array<double, 4> finger_y = {0.110, 0.111, 0.106, 0.109};
  for (int f = 0; f < 4; ++f) {
    for (int i = 0; i < 3; ++i) J[25 + 3 * f + i] = {base_x + 0.033 * i, finger_y[f], finger_z[f]};
  }
  J[37] = {0.722, 0.095, 0.02};
  J[38] = {0.748, 0.088, 0.05};
  J[39] = {0.768, 0.083, 0.07};
  // Right side mirrors the left: (2,1) (5,4) (8,7) (11,10) (14,13) (17,16) (19,18) (21,20) (24,23), hands.
  const int pairs[][2] = {{2, 1}, {5, 4}, {8, 7}, {11, 10}, {14, 13}, {17, 16}, {19, 18}, {21, 20}, {24, 23}};
  for (const auto& p : pairs) J[p[0]] = mirror(J[p[1]]);
  for (int i = 0; i < 15; ++i) J[40 + i] = mirror(J[25 + i]);

  // Bones: from the joint towards where its segment ends.
  const auto& parents = SmplxParents();
  for (int j = 0; j < kNumJoints; ++j) {
    s.bone_a[j] = J[j];
    s.skinned[j] = true;
  }
  auto set = [&](int j, const Vector3d& b) { s.bone_b[j] = b; };
  set(0, {0.0, -0.30, -0.01});
  s.bone_a[0] = {0.0, -0.43, 0.0};
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const int o = side;  // left joints have the smaller index of each pair
    set(1 + o, J[4 + o]);
    set(4 + o, J[7 + o]);
    set(7 + o, J[10 + o]);
    set(10 + o, Vector3d(0.12 * sx, -1.28, 0.17));
    set(13 + o, J[16 + o]);
    set(16 + o, J[18 + o]);
    set(18 + o, J[20 + o]);
    set(20 + o, Vector3d(0.765 * sx, 0.108, -0.005));
    s.skinned[23 + o] = false;  // no eyeballs on the mannequin
    s.bone_b[23 + o] = J[23 + o];
    const int hand0 = side == 0 ? 25 : 40;
    for (int f = 0; f < 5; ++f) {
      for (int i = 0; i < 3; ++i) {
        const int j = hand0 + 3 * f + i;
        if (i < 2) {
          set(j, J[j + 1]);
        } else {
          set(j, J[j] + (J[j] - J[j - 1]).normalized() * 0.025);
        }
      }
    }
  }
  set(3, J[6]);
  set(6, J[9]);
  set(9, J[12]);
  set(12, J[15]);
  set(15, Vector3d(0.0, 0.40, 0.01));
  set(22, Vector3d(0.0, 0.245, 0.095));
  (void)parents;
  return s;
}

// ---------------------------------------------------------------- implicit field
struct Primitive {
  bool ellipsoid = false;
  Vector3d a = Vector3d::Zero(), b = Vector3d::Zero();  // capsule ends / ellipsoid centre (a)
  double ra = 0, rb = 0;
  Vector3d radii = Vector3d::Zero();  // ellipsoid semi-axes
  double blend = 0.025;               // smooth-union radius with what came before
};

double Distance(const Primitive& p, const Vector3d& x) {
  if (p.ellipsoid) {
    const Vector3d q = x - p.a;
    const double k0 = q.cwiseQuotient(p.radii).norm();
    const double k1 = q.cwiseQuotient(p.radii.cwiseProduct(p.radii)).norm();
    if (k1 < 1e-12) return -p.radii.minCoeff();
    return k0 * (k0 - 1.0) / k1;
  }
  const Vector3d ab = p.b - p.a;
  const double t = std::clamp((x - p.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (x - (p.a + t * ab)).norm() - (p.ra + t * (p.rb - p.ra));
}

double SmoothMin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

std::vector<Primitive> MakePrimitives(const Skeleton& s) {
  std::vector<Primitive> prims;
  auto capsule = [&](const Vector3d& a, const Vector3d& b, double ra, double rb, double blend = 0.025) {
    Primitive p;
    p.a = a;
    p.b = b;
    p.ra = ra;
    p.rb = rb;
    p.blend = blend;
    prims.push_back(p);
  };
  auto ellipsoid = [&](const Vector3d& c, const Vector3d& r, double blend = 0.04) {
    Primitive p;
    p.ellipsoid = true;
    p.a = c;
    p.radii = r;
    p.blend = blend;
    prims.push_back(p);
  };
  const auto& J = s.joints;
  // Trunk.
  ellipsoid({0.0, -0.37, -0.005}, {0.165, 0.12, 0.11}, 0.0);
  ellipsoid({0.0, -0.20, 0.005}, {0.145, 0.13, 0.105});
  ellipsoid({0.0, -0.02, 0.0}, {0.16, 0.15, 0.11});
  ellipsoid({0.0, 0.085, -0.01}, {0.185, 0.075, 0.095});
  // Neck and head.
  capsule(J[12] + Vector3d(0, -0.02, 0), J[15], 0.055, 0.052);
  ellipsoid({0.0, 0.325, 0.01}, {0.078, 0.102, 0.094});
  ellipsoid({0.0, 0.262, 0.045}, {0.055, 0.04, 0.05}, 0.03);               // jaw / chin
  capsule({0.0, 0.325, 0.095}, {0.0, 0.298, 0.118}, 0.011, 0.013, 0.015);  // nose
  for (double sx : {1.0, -1.0}) {
    ellipsoid({0.079 * sx, 0.322, 0.0}, {0.014, 0.028, 0.02}, 0.012);  // ears
    const int o = sx > 0 ? 0 : 1;
    // Shoulders and arms.
    capsule(J[13 + o], J[16 + o], 0.06, 0.055, 0.04);
    capsule(J[16 + o], J[18 + o], 0.052, 0.041);
    capsule(J[18 + o], J[20 + o], 0.04, 0.031);
    // Hand: palm, a mitten of fused fingers, and a thumb.
    ellipsoid({0.742 * sx, 0.108, -0.004}, {0.052, 0.016, 0.042}, 0.03);
    ellipsoid({0.835 * sx, 0.108, -0.004}, {0.062, 0.0125, 0.039}, 0.02);
    const int t0 = sx > 0 ? 37 : 52;
    capsule(J[t0] + Vector3d(-0.02 * sx, 0.005, -0.01), J[t0 + 1], 0.016, 0.013, 0.03);
    capsule(J[t0 + 1], J[t0 + 2], 0.013, 0.012, 0.008);
    capsule(J[t0 + 2], s.bone_b[t0 + 2], 0.012, 0.011, 0.006);
    // Legs and feet.
    capsule(J[1 + o] + Vector3d(0, 0.03, 0), J[4 + o], 0.088, 0.056, 0.05);
    capsule(J[4 + o], J[7 + o], 0.054, 0.036);
    ellipsoid({0.115 * sx, -1.262, 0.055}, {0.046, 0.038, 0.125}, 0.03);
    ellipsoid({0.11 * sx, -1.255, -0.035}, {0.038, 0.045, 0.045}, 0.03);  // heel
  }
  return prims;
}

double Field(const std::vector<Primitive>& prims, const Vector3d& x) {
  double f = Distance(prims[0], x);
  for (std::size_t i = 1; i < prims.size(); ++i) f = SmoothMin(f, Distance(prims[i], x), prims[i].blend);
  return f;
}

// ---------------------------------------------------------------- surface nets
struct Surface {
  std::vector<Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;
};

Surface SurfaceNets(const std::vector<Primitive>& prims, const Vector3d& lo, const Vector3d& hi, double h) {
  // x nodes at integer multiples of h, symmetric about the body's midplane x = 0.
  const int mx = static_cast<int>(std::ceil(std::max(-lo.x(), hi.x()) / h));
  const int nx = 2 * mx + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / h)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / h)) + 1;
  auto node = [&](int i, int j, int k) { return (static_cast<std::size_t>(k) * ny + j) * nx + i; };
  auto pos = [&](int i, int j, int k) { return Vector3d((i - mx) * h, lo.y() + j * h, lo.z() + k * h); };
  std::vector<double> f(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        double v = Field(prims, pos(i, j, k));
        if (v == 0.0) v = 1e-12;  // no node exactly on the surface
        f[node(i, j, k)] = v;
      }
    }
  }
  // One vertex per cell with a sign change, at the mean of its edge crossings.
  Surface s;
  std::vector<int> cell_vertex(static_cast<std::size_t>(nx) * ny * nz, -1);
  static const int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                    {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  static const int kEdge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                   {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int k = 0; k + 1 < nz; ++k) {
    for (int j = 0; j + 1 < ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        double v[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          v[c] = f[node(i + kCorner[c][0], j + kCorner[c][1], k + kCorner[c][2])];
          inside += v[c] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        Vector3d sum = Vector3d::Zero();
        int n = 0;
        for (const auto& e : kEdge) {
          const double a = v[e[0]], b = v[e[1]];
          if ((a < 0) == (b < 0)) continue;
          const double t = a / (a - b);
          const Vector3d pa = pos(i + kCorner[e[0]][0], j + kCorner[e[0]][1], k + kCorner[e[0]][2]);
          const Vector3d pb = pos(i + kCorner[e[1]][0], j + kCorner[e[1]][1], k + kCorner[e[1]][2]);
          sum += pa + t * (pb - pa);
          ++n;
        }
        cell_vertex[node(i, j, k)] = static_cast<int>(s.vertices.size());
        s.vertices.push_back(sum / n);
      }
    }
  }
  // One quad per grid edge with a sign change, oriented so that its normal points outside.
  auto quad = [&](int c0, int c1, int c2, int c3, bool flip) {
    std::array<int, 4> q = {c0, c1, c2, c3};
    if (flip) std::swap(q[1], q[3]);
    const double d02 = (s.vertices[q[0]] - s.vertices[q[2]]).squaredNorm();
    const double d13 = (s.vertices[q[1]] - s.vertices[q[3]]).squaredNorm();
    if (d02 <= d13) {
      s.faces.push_back({q[0], q[1], q[2]});
      s.faces.push_back({q[0], q[2], q[3]});
    } else {
      s.faces.push_back({q[0], q[1], q[3]});
      s.faces.push_back({q[1], q[2], q[3]});
    }
  };
  auto cv = [&](int i, int j, int k) { return cell_vertex[node(i, j, k)]; };
  for (int k = 1; k + 1 < nz; ++k) {
    for (int j = 1; j + 1 < ny; ++j) {
      for (int i = 1; i + 1 < nx; ++i) {
        const bool in0 = f[node(i, j, k)] < 0;
        // Edge along +x: inside at the start means the outward normal is +x.
        if (in0 != (f[node(i + 1, j, k)] < 0)) {
          quad(cv(i, j - 1, k - 1), cv(i, j, k - 1), cv(i, j, k), cv(i, j - 1, k), !in0);
        }
        if (in0 != (f[node(i, j + 1, k)] < 0)) {
          quad(cv(i - 1, j, k - 1), cv(i - 1, j, k), cv(i, j, k), cv(i, j, k - 1), !in0);
        }
        if (in0 != (f[node(i, j, k + 1)] < 0)) {
          quad(cv(i - 1, j - 1, k), cv(i, j - 1, k), cv(i, j, k), cv(i - 1, j, k), !in0);
        }
      }
    }
  }
  // Move vertices onto the iso-surface (a few damped Newton steps, at most h/2 each).
  for (Vector3d& p : s.vertices) {
    for (int it = 0; it < 3; ++it) {
      const double e = 1e-4;
      const double v = Field(prims, p);
      Vector3d g((Field(prims, p + Vector3d(e, 0, 0)) - Field(prims, p - Vector3d(e, 0, 0))) / (2 * e),
                 (Field(prims, p + Vector3d(0, e, 0)) - Field(prims, p - Vector3d(0, e, 0))) / (2 * e),
                 (Field(prims, p + Vector3d(0, 0, e)) - Field(prims, p - Vector3d(0, 0, e))) / (2 * e));
      if (g.squaredNorm() < 1e-12) break;
      Vector3d step = -v * g / g.squaredNorm();
      if (step.norm() > 0.5 * h) step *= 0.5 * h / step.norm();
      p += step;
    }
  }
  return s;
}

// Every directed edge once, and its reverse once: closed, oriented, no pinched edges.
bool IsClosedManifold(const Surface& s) {
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(s.faces.size() * 3);
  auto key = [](int a, int b) { return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b); };
  for (const auto& f : s.faces) {
    for (int c = 0; c < 3; ++c) {
      if (f[c] == f[(c + 1) % 3]) return false;
      if (++directed[key(f[c], f[(c + 1) % 3])] > 1) return false;
    }
  }
  for (const auto& [k, n] : directed) {
    if (directed.count(key(static_cast<int>(k & 0xffffffffu), static_cast<int>(k >> 32))) == 0) return false;
  }
  return !s.faces.empty();
}

double SegmentDistance(const Vector3d& x, const Vector3d& a, const Vector3d& b, Vector3d* closest = nullptr) {
  const Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((x - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  const Vector3d q = a + t * ab;
  if (closest) *closest = q;
  return (x - q).norm();
}

double F32(double v) { return static_cast<double>(static_cast<float>(v)); }

double Bump(const Vector3d& x, const Vector3d& c, double sigma) {
  return std::exp(-(x - c).squaredNorm() / (2 * sigma * sigma));
}

}  // namespace

void WriteMannequinModel(const std::filesystem::path& npz_path, const MannequinOptions& options) {
  HOI_CHECK(options.height_m > 0.5 && options.height_m < 2.5, "mannequin: height {} m outside (0.5, 2.5)",
            options.height_m);
  HOI_CHECK(options.num_betas >= 0 && options.num_betas <= 10, "mannequin: num_betas {} outside [0, 10]",
            options.num_betas);
  Skeleton sk = MakeSkeleton();
  const std::vector<Primitive> prims = MakePrimitives(sk);
  // Surface nets can pinch two sheets into one cell; try a few nearby spacings (a fixed
  // sequence, so the result is deterministic) and keep the first closed 2-manifold.
  Surface surf;
  for (double h : {0.02, 0.0195, 0.0205, 0.019, 0.021, 0.0185, 0.0215}) {
    surf = SurfaceNets(prims, Vector3d(-0.98, -1.36, -0.24), Vector3d(0.98, 0.48, 0.30), h);
    if (IsClosedManifold(surf)) break;
  }
  HOI_CHECK(IsClosedManifold(surf), "mannequin: could not build a closed 2-manifold surface");

  // Scale the whole design about the floor point so that the mesh is `height_m` tall.
  double ymin = 1e9, ymax = -1e9;
  for (const auto& v : surf.vertices) {
    ymin = std::min(ymin, v.y());
    ymax = std::max(ymax, v.y());
  }
  const double scale = options.height_m / (ymax - ymin);
  const Vector3d origin(0.0, sk.floor_y, 0.0);
  auto scaled = [&](const Vector3d& p) { return origin + scale * (p - origin); };
  for (int j = 0; j < kNumJoints; ++j) {
    sk.joints[j] = scaled(sk.joints[j]);
    sk.bone_a[j] = scaled(sk.bone_a[j]);
    sk.bone_b[j] = scaled(sk.bone_b[j]);
  }
  const int nv = static_cast<int>(surf.vertices.size());
  const int nf = static_cast<int>(surf.faces.size());
  std::vector<Vector3d> v(nv);
  for (int i = 0; i < nv; ++i) {
    v[i] = scaled(surf.vertices[i]);
    for (int c = 0; c < 3; ++c) v[i][c] = F32(v[i][c]);
  }
  // Area-weighted normals.
  std::vector<Vector3d> normal(nv, Vector3d::Zero());
  for (const auto& f : surf.faces) {
    const Vector3d n = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]);
    for (int c = 0; c < 3; ++c) normal[f[c]] += n;
  }
  for (auto& n : normal) n.normalize();

  // Skinning weights: nearest bones, exp(-(d - d_min)/1.2 cm), top 4, >= 0.02, rows sum to 1.
  std::vector<std::array<double, kNumJoints>> w(nv);
  std::vector<int> dominant(nv, 0);
  std::vector<Vector3d> bone_point(nv);
  for (int i = 0; i < nv; ++i) {
    std::array<double, kNumJoints> d{};
    double dmin = 1e9;
    for (int j = 0; j < kNumJoints; ++j) {
      d[j] = sk.skinned[j] ? SegmentDistance(v[i], sk.bone_a[j], sk.bone_b[j]) : 1e9;
      if (d[j] < dmin) {
        dmin = d[j];
        dominant[i] = j;
      }
    }
    SegmentDistance(v[i], sk.bone_a[dominant[i]], sk.bone_b[dominant[i]], &bone_point[i]);
    std::array<std::pair<double, int>, kNumJoints> order;
    for (int j = 0; j < kNumJoints; ++j) order[j] = {d[j], j};
    std::sort(order.begin(), order.end());
    w[i].fill(0.0);
    double sum = 0;
    for (int r = 0; r < 4; ++r) {
      const double x = std::exp(-(order[r].first - dmin) / (0.012 * scale));
      if (x < 0.02) break;
      w[i][order[r].second] = x;
      sum += x;
    }
    double fsum = 0;
    int last = -1;
    for (int j = 0; j < kNumJoints; ++j) {
      if (w[i][j] == 0) continue;
      w[i][j] = F32(w[i][j] / sum);
      fsum += w[i][j];
      last = j;
    }
    w[i][last] = F32(w[i][last] + (1.0 - fsum));
  }

  // Joint regressor: minimum-norm affine weights of the 24 vertices nearest each joint that
  // reproduce the joint exactly (rows sum to 1).
  std::vector<double> jreg(static_cast<std::size_t>(kNumJoints) * nv, 0.0);
  for (int j = 0; j < kNumJoints; ++j) {
    std::vector<std::pair<double, int>> near(nv);
    for (int i = 0; i < nv; ++i) near[i] = {(v[i] - sk.joints[j]).squaredNorm(), i};
    const int k = std::min(24, nv);
    std::partial_sort(near.begin(), near.begin() + k, near.end());
    Vector3d c = Vector3d::Zero();
    for (int r = 0; r < k; ++r) c += v[near[r].second];
    c /= k;
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    for (int r = 0; r < k; ++r) ata += (v[near[r].second] - c) * (v[near[r].second] - c).transpose();
    const Vector3d lambda = ata.ldlt().solve(sk.joints[j] - c);
    double fsum = 0;
    for (int r = 0; r < k; ++r) {
      const double x = F32(1.0 / k + (v[near[r].second] - c).dot(lambda));
      jreg[static_cast<std::size_t>(j) * nv + near[r].second] = x;
      fsum += x;
    }
    jreg[static_cast<std::size_t>(j) * nv + near[0].second] += 1.0 - fsum;
  }

  // Shape directions (V, 3, 400): 300 shape columns then 100 expression columns.
  constexpr int kCols = 400;
  std::vector<float> shapedirs(static_cast<std::size_t>(nv) * 3 * kCols, 0.0f);
  auto set_dir = [&](int i, int col, const Vector3d& d) {
    for (int c = 0; c < 3; ++c)
      shapedirs[(static_cast<std::size_t>(i) * 3 + c) * kCols + col] = static_cast<float>(d[c]);
  };
  const Vector3d head_c = scaled(Vector3d(0.0, 0.325, 0.01));
  const double hip_y = sk.joints[1].y(), floor_y = sk.floor_y;
  const double shoulder_x = sk.joints[16].x();
  auto is_trunk = [](int j) { return j == 0 || j == 3 || j == 6 || j == 9; };
  auto is_head = [](int j) { return j == 15 || j == 22 || j == 12; };
  for (int i = 0; i < nv; ++i) {
    const Vector3d& p = v[i];
    const int dj = dominant[i];
    std::array<Vector3d, 10> d;
    d.fill(Vector3d::Zero());
    d[0] = 0.03 * (p - origin);         // overall size
    d[1] = 0.12 * (p - bone_point[i]);  // girth
    if (is_trunk(dj) && p.z() > 0)
      d[2] = Vector3d(0, 0, 0.025 * Bump(p, sk.joints[3] + Vector3d(0, 0, 0.1), 0.1));  // belly
    if (std::abs(p.x()) > 0.6 * shoulder_x)
      d[3] = Vector3d(
          (p.x() > 0 ? 1 : -1) * 0.02 * std::min(1.0, (std::abs(p.x()) - 0.6 * shoulder_x) / (0.4 * shoulder_x)), 0,
          0);                                                                                   // shoulder width
    d[4] = Vector3d(0, 0.03 * std::clamp((p.y() - floor_y) / (hip_y - floor_y), 0.0, 1.0), 0);  // leg length
    if (std::abs(p.x()) > shoulder_x)
      d[5] = Vector3d((p.x() > 0 ? 1 : -1) * 0.04 * std::min(1.0, (std::abs(p.x()) - shoulder_x) / 0.6), 0,
                      0);                                                                       // arm length
    if (is_head(dj) && dj != 12) d[6] = 0.06 * (p - head_c);                                    // head size
    if (dj == 0 || dj == 1 || dj == 2) d[7] = Vector3d(0.015 * std::tanh(p.x() / 0.05), 0, 0);  // hip width
    if (dj == 6 || dj == 9) d[8] = Vector3d(0, 0, 0.1 * (p.z() - sk.joints[dj].z()));           // chest depth
    if (p.y() > sk.joints[12].y())
      d[9] = Vector3d(0, 0.015 * std::min(1.0, (p.y() - sk.joints[12].y()) / 0.06), 0);  // neck length
    for (int b = 0; b < options.num_betas; ++b) set_dir(i, b, d[b]);
    // Expressions: localised face deformations (columns 300..309).
    if (is_head(dj) || dj == 12) {
      const Vector3d chin = scaled(Vector3d(0.0, 0.245, 0.09));
      const Vector3d mouth = scaled(Vector3d(0.0, 0.27, 0.1));
      const Vector3d brow = scaled(Vector3d(0.0, 0.355, 0.095));
      std::array<Vector3d, 10> e;
      e[0] = Vector3d(0, -0.015, 0.004) * Bump(p, chin, 0.03);                            // mouth open
      e[1] = Vector3d(0.006 * std::tanh(p.x() / 0.02), 0.006, 0) * Bump(p, mouth, 0.03);  // smile
      e[2] = Vector3d(0, 0.008, 0) * Bump(p, brow, 0.03);                                 // brows up
      e[3] = normal[i] * 0.008 *
             (Bump(p, mouth + Vector3d(0.04, 0.02, -0.02), 0.025) +
              Bump(p, mouth + Vector3d(-0.04, 0.02, -0.02), 0.025));                       // cheeks
      e[4] = Vector3d(0, 0, 0.008) * Bump(p, mouth, 0.02);                                 // lips forward
      e[5] = Vector3d(0, -0.006, 0) * Bump(p, brow, 0.03);                                 // frown
      e[6] = Vector3d(0.006, 0, 0) * Bump(p, mouth, 0.025);                                // mouth left
      e[7] = Vector3d(0, 0, 0.006) * Bump(p, chin, 0.03);                                  // chin forward
      e[8] = normal[i] * -0.004 * Bump(p, mouth, 0.02);                                    // lips pressed
      e[9] = Vector3d(0, 0.004, 0.002) * Bump(p, scaled(Vector3d(0.0, 0.3, 0.12)), 0.02);  // nose wrinkle
      for (int b = 0; b < 10; ++b) set_dir(i, 300 + b, e[b]);
    }
  }

  // Pose correctives: at blends between two bones, push out along the normal when the joint
  // bends (the diagonal of R - I is negative), against LBS volume loss.
  constexpr int kPoseCols = (kNumJoints - 1) * 9;
  std::vector<float> posedirs(static_cast<std::size_t>(nv) * 3 * kPoseCols, 0.0f);
  for (int i = 0; i < nv; ++i) {
    for (int j = 1; j < kNumJoints; ++j) {
      const double wj = w[i][j];
      if (wj <= 0 || wj >= 1) continue;
      const Vector3d d = -0.006 * 4 * wj * (1 - wj) * normal[i];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          posedirs[(static_cast<std::size_t>(i) * 3 + c) * kPoseCols + 9 * (j - 1) + 4 * r] = static_cast<float>(d[c]);
        }
      }
    }
  }

  // Hand PCA: orthonormal DCT-II rows; mean pose: fingers slightly curled towards the palm.
  std::vector<double> comps(45 * 45);
  for (int k = 0; k < 45; ++k) {
    const double sk2 = k == 0 ? std::sqrt(1.0 / 45) : std::sqrt(2.0 / 45);
    for (int n = 0; n < 45; ++n) comps[k * 45 + n] = sk2 * std::cos(std::numbers::pi * (n + 0.5) * k / 45);
  }
  std::vector<double> mean_l(45, 0.0), mean_r(45, 0.0);
  for (int jj = 0; jj < 15; ++jj) {
    const bool thumb = jj >= 12;
    mean_l[3 * jj + 2] = thumb ? -0.05 : -0.15;
    mean_r[3 * jj + 2] = thumb ? 0.05 : 0.15;
  }

  // Landmarks: 51 points on the face, each on the triangle nearest to a designed spot.
  std::vector<Vector3d> face_c(nf);
  for (int f = 0; f < nf; ++f) {
    face_c[f] = (v[surf.faces[f][0]] + v[surf.faces[f][1]] + v[surf.faces[f][2]]) / 3.0;
  }
  auto nearest_face = [&](const Vector3d& target) {
    int best = 0;
    double bd = 1e9;
    for (int f = 0; f < nf; ++f) {
      if (face_c[f].z() < head_c.z()) continue;  // front of the body only
      const double dd = (face_c[f] - target).squaredNorm();
      if (dd < bd) {
        bd = dd;
        best = f;
      }
    }
    return best;
  };
  auto bary_of = [&](int f, const Vector3d& target) {
    const Vector3d a = v[surf.faces[f][0]], b = v[surf.faces[f][1]], c = v[surf.faces[f][2]];
    const Vector3d n = (b - a).cross(c - a);
    const double area = n.squaredNorm();
    Vector3d l(1.0 / 3, 1.0 / 3, 1.0 / 3);
    if (area > 0) {
      l[0] = (c - b).cross(target - b).dot(n) / area;
      l[1] = (a - c).cross(target - c).dot(n) / area;
      l[2] = 1.0 - l[0] - l[1];
      l = l.cwiseMax(0.0);
      l /= l.sum();
    }
    for (int q = 0; q < 3; ++q) l[q] = F32(l[q]);
    l[2] = 1.0 - l[0] - l[1];
    return l;
  };
  std::vector<std::int64_t> lmk_idx;
  std::vector<double> lmk_bary;
  const Vector3d face_front = scaled(Vector3d(0.0, 0.31, 0.11));
  for (int l = 0; l < 51; ++l) {
    Vector3d t;
    if (l < 10)
      t = Vector3d(-0.045 + 0.01 * l, 0.355, 0.09);  // brows
    else if (l < 19)
      t = Vector3d(0.0, 0.345 - 0.006 * (l - 10), 0.1 + 0.002 * (l - 10));  // nose
    else if (l < 31)
      t = Vector3d((l < 25 ? 1 : -1) * (0.022 + 0.004 * ((l - 19) % 6)), 0.335, 0.088);  // eyes
    else
      t = Vector3d(0.025 * std::cos(2 * std::numbers::pi * (l - 31) / 20),
                   0.27 + 0.01 * std::sin(2 * std::numbers::pi * (l - 31) / 20), 0.095);  // mouth
    t = scaled(t + Vector3d(0, 0, 0)) + 0.0 * face_front;
    const int f = nearest_face(t);
    lmk_idx.push_back(f);
    const Vector3d b = bary_of(f, t);
    for (int q = 0; q < 3; ++q) lmk_bary.push_back(b[q]);
  }
  std::vector<std::int64_t> dyn_idx;
  std::vector<double> dyn_bary;
  std::vector<std::int64_t> contour_faces;
  std::vector<Vector3d> contour_bary;
  for (int c = 0; c < 17; ++c) {
    const double a = std::numbers::pi * (c / 16.0 - 0.5) * 0.9;
    const Vector3d t = scaled(Vector3d(0.075 * std::sin(a), 0.3 - 0.05 * std::cos(a), 0.02 + 0.06 * std::cos(a)));
    const int f = nearest_face(t);
    contour_faces.push_back(f);
    contour_bary.push_back(bary_of(f, t));
  }
  for (int r = 0; r < 79; ++r) {
    for (int c = 0; c < 17; ++c) {
      dyn_idx.push_back(contour_faces[c]);
      for (int q = 0; q < 3; ++q) dyn_bary.push_back(contour_bary[c][q]);
    }
  }

  // Assemble the arrays in the SMPL-X v1.1 key layout.
  std::vector<double> vt(static_cast<std::size_t>(nv) * 3), uv(static_cast<std::size_t>(nv) * 2),
      wflat(static_cast<std::size_t>(nv) * kNumJoints);
  for (int i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) vt[3 * i + c] = v[i][c];
    uv[2 * i] = F32(0.5 + std::atan2(v[i].x(), v[i].z()) / (2 * std::numbers::pi));
    uv[2 * i + 1] = F32((v[i].y() - floor_y) / options.height_m);
    for (int j = 0; j < kNumJoints; ++j) wflat[static_cast<std::size_t>(i) * kNumJoints + j] = w[i][j];
  }
  std::vector<std::uint32_t> faces(static_cast<std::size_t>(nf) * 3);
  for (int f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) faces[3 * f + c] = static_cast<std::uint32_t>(surf.faces[f][c]);
  }
  std::vector<std::int64_t> kintree(2 * kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    kintree[j] = j == 0 ? 4294967295LL : SmplxParents()[j];
    kintree[kNumJoints + j] = j;
  }
  const std::int64_t V = nv, F = nf;
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("hands_componentsl", NpyArray::FromDoubles({45, 45}, comps));
  arrays.emplace_back("ft", NpyArray::FromUInt32s({F, 3}, faces));
  arrays.emplace_back("weights", NpyArray::FromDoubles({V, kNumJoints}, wflat));
  arrays.emplace_back("posedirs", NpyArray::FromFloats({V, 3, kPoseCols}, posedirs));
  arrays.emplace_back("hands_meanr", NpyArray::FromDoubles({45}, mean_r));
  arrays.emplace_back("lmk_faces_idx", NpyArray::FromInt64s({51}, lmk_idx));
  arrays.emplace_back("hands_meanl", NpyArray::FromDoubles({45}, mean_l));
  arrays.emplace_back("J_regressor", NpyArray::FromDoubles({kNumJoints, V}, jreg));
  arrays.emplace_back("dynamic_lmk_faces_idx", NpyArray::FromInt64s({79, 17}, dyn_idx));
  arrays.emplace_back("hands_componentsr", NpyArray::FromDoubles({45, 45}, comps));
  arrays.emplace_back("lmk_bary_coords", NpyArray::FromDoubles({51, 3}, lmk_bary));
  arrays.emplace_back("vt", NpyArray::FromDoubles({V, 2}, uv));
  arrays.emplace_back("allow_pickle", NpyArray::FromBools({}, {true}));
  arrays.emplace_back("shapedirs", NpyArray::FromFloats({V, 3, kCols}, shapedirs));
  arrays.emplace_back("f", NpyArray::FromUInt32s({F, 3}, faces));
  arrays.emplace_back("dynamic_lmk_bary_coords", NpyArray::FromDoubles({79, 17, 3}, dyn_bary));
  arrays.emplace_back("kintree_table", NpyArray::FromInt64s({2, kNumJoints}, kintree));
  arrays.emplace_back("v_template", NpyArray::FromDoubles({V, 3}, vt));
  arrays.emplace_back("hands_coeffsl", NpyArray::FromDoubles({12, 45}, std::vector<double>(12 * 45, 0.0)));
  arrays.emplace_back("hands_coeffsr", NpyArray::FromDoubles({12, 45}, std::vector<double>(12 * 45, 0.0)));
  WriteNpz(npz_path, arrays, NpzCompression::kDeflate);
}

}  // namespace hoi::body
