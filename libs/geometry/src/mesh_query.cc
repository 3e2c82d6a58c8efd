#include "hoi/geometry/mesh_query.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"

namespace hoi::geometry {

ClosestPoint ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  // Voronoi-region walk (after Ericson, Real-Time Collision Detection §5.1.5).
  ClosestPoint r;
  auto finish = [&](double u, double v, double w) {
    r.barycentric = Eigen::Vector3d(u, v, w);
    r.point = u * a + v * b + w * c;
    r.distance = (p - r.point).norm();
    return r;
  };
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return finish(1, 0, 0);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return finish(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return finish(1 - v, v, 0);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return finish(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return finish(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return finish(0, 1 - w, w);
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) {
    // Degenerate (zero-area) triangle: nearest of the three edges.
    ClosestPoint best;
    best.distance = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d corners[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& s = corners[e];
      const Eigen::Vector3d& t = corners[(e + 1) % 3];
      const Eigen::Vector3d st = t - s;
      const double len2 = st.squaredNorm();
      const double u = len2 > 0 ? std::clamp((p - s).dot(st) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d q = s + u * st;
      const double d = (p - q).norm();
      if (d < best.distance) {
        Eigen::Vector3d bc = Eigen::Vector3d::Zero();
        bc(e) = 1 - u;
        bc((e + 1) % 3) += u;
        best.point = q;
        best.distance = d;
        best.barycentric = bc;
      }
    }
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return finish(1 - v - w, v, w);
}

namespace {

constexpr int kLeafSize = 8;
constexpr double kInv4Pi = 1.0 / (4.0 * std::numbers::pi);

struct Node {
  Eigen::Vector3d lo, hi;  // bounding box
  int first = 0;           // first triangle (BVH order) when leaf; left child otherwise
  int count = 0;           // > 0: leaf with `count` triangles
  int right = -1;          // right child (internal nodes)
};

struct Tri {
  Eigen::Vector3d a, b, c;
};

// Far-field data of one BVH node for the winding number, compact (the traversal touches
// hundreds of nodes per query). The Gauss integrand (x − q)·n / (4π|x − q|³) is expanded about
// `center` (area-weighted centroid) up to second moments of the surface:
//   w ≈ [N·r + tr M] / d³ − 3 rᵀMr / d⁵ − 1.5 (g·r) / d⁵ + 7.5 C(r) / d⁷,   r = center − q,
// with N = Σ area·n, M = Σ ∫(x − c)·nᵀ, T_ijk = Σ n_i ∫(x − c)_j (x − c)_k, g_k = 2 Σ_i T_iik +
// Σ_j T_kjj, C(r) = Σ T_ijk r_i r_j r_k; all coefficients pre-divided by 4π.
struct WNode {
  double center[3];
  float radius2;  // squared radius of the sphere about center holding every vertex
  float n[3];     // N
  float trace_m;  // tr M
  float m[6];     // symmetric part of M as monomials xx yy zz xy xz yz
  float g[3];
  float c[10];                           // cubic monomials xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz
  int first = 0, count = 0, right = -1;  // as Node
};

inline double BoxDistance2(const Node& n, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = (n.lo - p).cwiseMax(p - n.hi).cwiseMax(0.0);
  return d.squaredNorm();
}

inline double TriangleSolidAngle(const Tri& t, const Eigen::Vector3d& q) {
  const Eigen::Vector3d a = t.a - q, b = t.b - q, c = t.c - q;
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(num, den);
}

}  // namespace

struct MeshQuery::Impl {
  Points vertices;
  Faces faces;
  std::vector<Tri> tris;   // triangles in BVH order
  std::vector<int> order;  // BVH position -> original face index
  std::vector<Node> nodes;
  std::vector<WNode> wnodes;  // same indexing as nodes

  int Build(int begin, int end, const std::vector<Eigen::Vector3d>& centroids, const std::vector<Tri>& src) {
    const int id = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo, clo = lo, chi = hi;
    for (int i = begin; i < end; ++i) {
      const Tri& t = src[order[i]];
      lo = lo.cwiseMin(t.a).cwiseMin(t.b).cwiseMin(t.c);
      hi = hi.cwiseMax(t.a).cwiseMax(t.b).cwiseMax(t.c);
      clo = clo.cwiseMin(centroids[order[i]]);
      chi = chi.cwiseMax(centroids[order[i]]);
    }
    nodes[id].lo = lo;
    nodes[id].hi = hi;
    if (end - begin <= kLeafSize) {
      nodes[id].first = begin;
      nodes[id].count = end - begin;
      return id;
    }
    int axis = 0;
    (chi - clo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int x, int y) { return centroids[x](axis) < centroids[y](axis); });
    const int left = Build(begin, mid, centroids, src);
    const int right = Build(mid, end, centroids, src);
    nodes[id].first = left;
    nodes[id].right = right;
    return id;
  }

  // Fills wnodes from nodes (triangles already in BVH order).
  void ComputeWindingData() {
    // Moments in double, bottom-up: a leaf sums its triangles, an internal node shifts its
    // children's moments to its own centre (children have larger ids than their parent).
    struct Moments {
      double area = 0;
      Eigen::Vector3d center = Eigen::Vector3d::Zero(), nsum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();  // m(a, b) = Σ ∫ (x − center)_a n_b dA
      double t3[3][3][3] = {};                      // t3[i][j][k] = Σ ∫ n_i (x − center)_j (x − center)_k dA
    };
    wnodes.resize(nodes.size());
    // Post-order recursion (depth ~ log2 #F) keeps only one path of moments alive.
    std::function<Moments(int)> visit = [&](int id) -> Moments {
      const Node& n = nodes[static_cast<std::size_t>(id)];
      Moments mo;
      if (n.count > 0) {
        Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
        for (int i = n.first; i < n.first + n.count; ++i) {
          const Tri& t = tris[i];
          const Eigen::Vector3d an = 0.5 * (t.b - t.a).cross(t.c - t.a);
          const double ar = an.norm();
          mo.area += ar;
          weighted += ar * (t.a + t.b + t.c) / 3.0;
          mo.nsum += an;
        }
        mo.center = mo.area > 0 ? Eigen::Vector3d(weighted / mo.area) : Eigen::Vector3d(0.5 * (n.lo + n.hi));
        for (int i = n.first; i < n.first + n.count; ++i) {
          const Tri& t = tris[i];
          const Eigen::Vector3d an = 0.5 * (t.b - t.a).cross(t.c - t.a);
          mo.m += ((t.a + t.b + t.c) / 3.0 - mo.center) * an.transpose();
          // ∫_t d·dᵀ dA = area/12 · (Σ d_v·d_vᵀ + S·Sᵀ), d_v = corner − center, S = Σ d_v.
          const Eigen::Vector3d d0 = t.a - mo.center, d1 = t.b - mo.center, d2 = t.c - mo.center, sum = d0 + d1 + d2;
          const Eigen::Matrix3d q =
              (d0 * d0.transpose() + d1 * d1.transpose() + d2 * d2.transpose() + sum * sum.transpose()) /
              12.0;  // times area; area·n̂ = an
          for (int a = 0; a < 3; ++a)
            for (int j = 0; j < 3; ++j)
              for (int k = 0; k < 3; ++k) mo.t3[a][j][k] += an(a) * q(j, k);
        }
      } else {
        const Moments l = visit(n.first);
        const Moments r = visit(n.right);
        mo.area = l.area + r.area;
        mo.center = mo.area > 0 ? Eigen::Vector3d((l.area * l.center + r.area * r.center) / mo.area)
                                : Eigen::Vector3d(0.5 * (n.lo + n.hi));
        for (const Moments* ch : {&l, &r}) {
          const Eigen::Vector3d d = ch->center - mo.center;
          mo.nsum += ch->nsum;
          mo.m += ch->m + d * ch->nsum.transpose();
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              for (int k = 0; k < 3; ++k) {
                mo.t3[i][j][k] += ch->t3[i][j][k] + d(k) * ch->m(j, i) + d(j) * ch->m(k, i) + d(j) * d(k) * ch->nsum(i);
              }
        }
      }
      int b = 0, e = 0;
      Range(n, &b, &e);
      double r2 = 0;
      for (int i = b; i < e; ++i) {
        const Tri& t = tris[i];
        r2 = std::max(
            {r2, (t.a - mo.center).squaredNorm(), (t.b - mo.center).squaredNorm(), (t.c - mo.center).squaredNorm()});
      }
      WNode& w = wnodes[static_cast<std::size_t>(id)];
      w.first = n.first;
      w.count = n.count;
      w.right = n.right;
      const double s = kInv4Pi;
      const Eigen::Matrix3d& m = mo.m;
      const auto& t3 = mo.t3;
      for (int k = 0; k < 3; ++k) w.center[k] = mo.center(k);
      w.radius2 = static_cast<float>(r2);
      for (int k = 0; k < 3; ++k) w.n[k] = static_cast<float>(s * mo.nsum(k));
      w.trace_m = static_cast<float>(s * m.trace());
      const double msym[6] = {m(0, 0), m(1, 1), m(2, 2), m(0, 1) + m(1, 0), m(0, 2) + m(2, 0), m(1, 2) + m(2, 1)};
      for (int k = 0; k < 6; ++k) w.m[k] = static_cast<float>(s * msym[k]);
      for (int k = 0; k < 3; ++k) {
        double g = 0;
        for (int i = 0; i < 3; ++i) g += 2.0 * t3[i][i][k] + t3[k][i][i];
        w.g[k] = static_cast<float>(s * g);
      }
      // Monomial index of r_i r_j r_k.
      auto mono = [](int i, int j, int k) {
        int cnt[3] = {0, 0, 0};
        ++cnt[i], ++cnt[j], ++cnt[k];
        if (cnt[0] == 3) return 0;
        if (cnt[1] == 3) return 1;
        if (cnt[2] == 3) return 2;
        if (cnt[0] == 2) return cnt[1] == 1 ? 3 : 4;
        if (cnt[1] == 2) return cnt[0] == 1 ? 5 : 6;
        if (cnt[2] == 2) return cnt[0] == 1 ? 7 : 8;
        return 9;
      };
      double c[10] = {};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int k = 0; k < 3; ++k) c[mono(i, j, k)] += t3[i][j][k];
      for (int k = 0; k < 10; ++k) w.c[k] = static_cast<float>(s * c[k]);
      return mo;
    };
    visit(0);
  }

  // Triangle range [b, e) under a node (BVH order is contiguous per subtree).
  void Range(const Node& n, int* b, int* e) const {
    const Node* lo = &n;
    while (lo->count == 0) lo = &nodes[lo->first];
    const Node* hi = &n;
    while (hi->count == 0) hi = &nodes[hi->right];
    *b = lo->first;
    *e = hi->first + hi->count;
  }

  ClosestPoint Closest(const Eigen::Vector3d& p) const {
    ClosestPoint best;
    best.distance = std::numeric_limits<double>::infinity();
    double best2 = std::numeric_limits<double>::infinity();
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[stack[--top]];
      if (BoxDistance2(n, p) >= best2) continue;
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) {
          const Tri& t = tris[i];
          ClosestPoint c = ClosestPointOnTriangle(p, t.a, t.b, t.c);
          const double d2 = c.distance * c.distance;
          if (d2 < best2) {
            best2 = d2;
            best = c;
            best.face = order[i];
          }
        }
        continue;
      }
      const int l = n.first, r = n.right;
      const double dl = BoxDistance2(nodes[l], p), dr = BoxDistance2(nodes[r], p);
      // Push the farther child first so the nearer one is visited next.
      if (dl < dr) {
        if (dr < best2) stack[top++] = r;
        if (dl < best2) stack[top++] = l;
      } else {
        if (dl < best2) stack[top++] = l;
        if (dr < best2) stack[top++] = r;
      }
    }
    return best;
  }

  double beta = 3.0;

  double Winding(const Eigen::Vector3d& q) const {
    const double beta2 = beta * beta;
    double omega = 0;  // solid angle sum (exact part) in steradians
    double w_far = 0;  // far-field contributions (already divided by 4π)
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    const WNode* const base = wnodes.data();
    while (top > 0) {
      const WNode& n = base[stack[--top]];
      const double x = n.center[0] - q.x(), y = n.center[1] - q.y(), z = n.center[2] - q.z();
      const double d2 = x * x + y * y + z * z;
      if (d2 > beta2 * n.radius2) {
        const double inv2 = 1.0 / d2;
        const double inv3 = inv2 / std::sqrt(d2);
        const double inv5 = inv3 * inv2;
        const double inv7 = inv5 * inv2;
        const double nr = n.n[0] * x + n.n[1] * y + n.n[2] * z;
        const double xx = x * x, yy = y * y, zz = z * z;
        const double q2 = n.m[0] * xx + n.m[1] * yy + n.m[2] * zz + n.m[3] * x * y + n.m[4] * x * z + n.m[5] * y * z;
        const double gr = n.g[0] * x + n.g[1] * y + n.g[2] * z;
        const double c3 = n.c[0] * xx * x + n.c[1] * yy * y + n.c[2] * zz * z + n.c[3] * xx * y + n.c[4] * xx * z +
                          n.c[5] * x * yy + n.c[6] * yy * z + n.c[7] * x * zz + n.c[8] * y * zz + n.c[9] * x * y * z;
        w_far += (nr + n.trace_m) * inv3 - (3.0 * q2 + 1.5 * gr) * inv5 + 7.5 * c3 * inv7;
        continue;
      }
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) omega += TriangleSolidAngle(tris[i], q);
        continue;
      }
      stack[top++] = n.right;
      stack[top++] = n.first;
    }
    return omega * kInv4Pi + w_far;
  }
};

MeshQuery::MeshQuery(const Points& vertices, const Faces& faces) : impl_(std::make_unique<Impl>()) {
  HOI_CHECK(faces.rows() > 0, "MeshQuery: mesh has no faces");
  HOI_CHECK(vertices.allFinite(), "MeshQuery: vertices contain non-finite values");
  const int nv = static_cast<int>(vertices.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      HOI_CHECK(faces(f, k) >= 0 && faces(f, k) < nv, "MeshQuery: face {} has vertex index {} out of range [0, {})", f,
                faces(f, k), nv);
    }
  }
  Impl& m = *impl_;
  m.vertices = vertices;
  m.faces = faces;
  const int nf = static_cast<int>(faces.rows());
  std::vector<Tri> tris(nf);
  std::vector<Eigen::Vector3d> centroids(nf);
  for (int f = 0; f < nf; ++f) {
    tris[f] = {vertices.row(faces(f, 0)).transpose(), vertices.row(faces(f, 1)).transpose(),
               vertices.row(faces(f, 2)).transpose()};
    centroids[f] = (tris[f].a + tris[f].b + tris[f].c) / 3.0;
  }
  m.order.resize(nf);
  for (int f = 0; f < nf; ++f) m.order[f] = f;
  m.nodes.reserve(static_cast<std::size_t>(4 * nf / kLeafSize + 8));
  m.Build(0, nf, centroids, tris);
  // Reorder in place (tris[i] = old tris[order[i]]) by following permutation cycles.
  std::vector<char> done(static_cast<std::size_t>(nf), 0);
  for (int i = 0; i < nf; ++i) {
    if (done[i]) continue;
    const Tri first = tris[i];
    int j = i;
    for (;;) {
      done[j] = 1;
      const int k = m.order[j];
      if (k == i) {
        tris[j] = first;
        break;
      }
      tris[j] = tris[k];
      j = k;
    }
  }
  m.tris = std::move(tris);
  m.ComputeWindingData();
}

MeshQuery::~MeshQuery() = default;
MeshQuery::MeshQuery(MeshQuery&&) noexcept = default;
MeshQuery& MeshQuery::operator=(MeshQuery&&) noexcept = default;

ClosestPoint MeshQuery::Closest(const Eigen::Vector3d& p) const { return impl_->Closest(p); }

Eigen::VectorXd MeshQuery::Distances(const Points& points) const {
  Eigen::VectorXd d(points.rows());
  ParallelFor(&DefaultThreadPool(), static_cast<std::size_t>(points.rows()), 256, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      d(r) = impl_->Closest(points.row(r).transpose()).distance;
    }
  });
  return d;
}

double MeshQuery::WindingNumber(const Eigen::Vector3d& p) const { return impl_->Winding(p); }

Eigen::VectorXd MeshQuery::WindingNumbers(const Points& points) const {
  Eigen::VectorXd w(points.rows());
  ParallelFor(&DefaultThreadPool(), static_cast<std::size_t>(points.rows()), 256, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      w(r) = impl_->Winding(points.row(r).transpose());
    }
  });
  return w;
}

double MeshQuery::WindingNumberExact(const Eigen::Vector3d& p) const {
  double omega = 0;
  for (const Tri& t : impl_->tris) omega += TriangleSolidAngle(t, p);
  return omega * kInv4Pi;
}

void MeshQuery::SetWindingBeta(double beta) {
  HOI_CHECK(beta >= 1.0 && std::isfinite(beta), "MeshQuery::SetWindingBeta: beta must be >= 1, got {}", beta);
  impl_->beta = beta;
}

double MeshQuery::WindingBeta() const { return impl_->beta; }

const Points& MeshQuery::Vertices() const { return impl_->vertices; }
const Faces& MeshQuery::FaceIndices() const { return impl_->faces; }

}  // namespace hoi::geometry
