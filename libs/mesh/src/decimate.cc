// Quadric error metric edge collapse (Garland & Heckbert 1997), written for hoikit: area-
// weighted plane quadrics plus boundary-preserving quadrics, optimal placement with fallback to
// the endpoints/midpoint, rejection of collapses that flip or degenerate faces or break the link
// condition (keeps a manifold manifold), and colours interpolated along the collapsed edge.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::mesh {

namespace {

using Quadric = Eigen::Matrix4d;

struct Candidate {
  double cost;
  int u, v;
  unsigned vu, vv;  // versions of u and v when computed
  bool operator>(const Candidate& o) const { return cost > o.cost; }
};

class Decimator {
 public:
  explicit Decimator(const TriangleMesh& m) : mesh_(m) {
    const int nv = m.NumVertices(), nf = m.NumFaces();
    pos_.resize(static_cast<std::size_t>(nv));
    for (int i = 0; i < nv; ++i) pos_[i] = m.vertices.row(i).transpose();
    has_colors_ = m.HasColors();
    if (has_colors_) {
      col_.resize(static_cast<std::size_t>(nv));
      for (int i = 0; i < nv; ++i) col_[i] = m.colors.row(i).transpose().cast<double>();
    }
    faces_.resize(static_cast<std::size_t>(nf));
    face_alive_.assign(static_cast<std::size_t>(nf), 1);
    vfaces_.resize(static_cast<std::size_t>(nv));
    alive_.assign(static_cast<std::size_t>(nv), 0);
    version_.assign(static_cast<std::size_t>(nv), 0);
    q_.assign(static_cast<std::size_t>(nv), Quadric::Zero());
    for (int f = 0; f < nf; ++f) {
      faces_[f] = m.faces.row(f).transpose();
      const int a = faces_[f](0), b = faces_[f](1), c = faces_[f](2);
      if (a == b || b == c || a == c) {
        face_alive_[f] = 0;
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        vfaces_[faces_[f](k)].push_back(f);
        alive_[faces_[f](k)] = 1;
      }
      const Eigen::Vector3d n = (pos_[b] - pos_[a]).cross(pos_[c] - pos_[a]);
      const double area2 = n.norm();
      if (area2 <= 0) continue;
      const Eigen::Vector3d un = n / area2;
      Eigen::Vector4d p(un.x(), un.y(), un.z(), -un.dot(pos_[a]));
      const Quadric k = 0.5 * area2 * p * p.transpose();
      for (int j = 0; j < 3; ++j) q_[faces_[f](j)] += k;
    }
    // Boundary edges: a plane through the edge perpendicular to its face, weighted heavily.
    std::unordered_map<long long, int> edge_count;
    auto key = [nv](int a, int b) { return static_cast<long long>(std::min(a, b)) * nv + std::max(a, b); };
    for (int f = 0; f < nf; ++f) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k) ++edge_count[key(faces_[f](k), faces_[f]((k + 1) % 3))];
    }
    for (int f = 0; f < nf; ++f) {
      if (!face_alive_[f]) continue;
      const Eigen::Vector3d n = FaceNormal(f);
      if (n.norm() <= 0) continue;
      for (int k = 0; k < 3; ++k) {
        const int a = faces_[f](k), b = faces_[f]((k + 1) % 3);
        if (edge_count[key(a, b)] != 1) continue;
        const Eigen::Vector3d e = pos_[b] - pos_[a];
        Eigen::Vector3d pn = e.cross(n);
        const double len = pn.norm();
        if (len <= 0) continue;
        pn /= len;
        Eigen::Vector4d p(pn.x(), pn.y(), pn.z(), -pn.dot(pos_[a]));
        const Quadric k2 = kBoundaryWeight * e.squaredNorm() * p * p.transpose();
        q_[a] += k2;
        q_[b] += k2;
      }
    }
    for (int i = 0; i < nv; ++i) alive_count_ += alive_[i];
  }

  TriangleMesh Run(int target) {
    for (int f = 0; f < static_cast<int>(faces_.size()); ++f) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k) {
        const int a = faces_[f](k), b = faces_[f]((k + 1) % 3);
        if (a < b)
          Push(a, b);  // each interior edge appears once with a < b in one of its faces
        else if (IsBoundaryEdge(a, b))
          Push(b, a);
      }
    }
    while (alive_count_ > target && !heap_.empty()) {
      const Candidate c = heap_.top();
      heap_.pop();
      if (!alive_[c.u] || !alive_[c.v] || version_[c.u] != c.vu || version_[c.v] != c.vv) continue;
      TryCollapse(c.u, c.v);
    }
    return Compact();
  }

 private:
  static constexpr double kBoundaryWeight = 1000.0;

  Eigen::Vector3d FaceNormal(int f) const {
    const auto& t = faces_[f];
    return (pos_[t(1)] - pos_[t(0)]).cross(pos_[t(2)] - pos_[t(0)]);
  }

  bool IsBoundaryEdge(int a, int b) const {
    int shared = 0;
    for (int f : vfaces_[a]) {
      if (!face_alive_[f]) continue;
      const auto& t = faces_[f];
      if (t(0) == b || t(1) == b || t(2) == b) ++shared;
    }
    return shared == 1;
  }

  // Optimal position for collapsing (u, v) and its cost.
  double Placement(int u, int v, Eigen::Vector3d* best) const {
    const Quadric q = q_[u] + q_[v];
    const Eigen::Matrix3d a = q.topLeftCorner<3, 3>();
    const Eigen::Vector3d b = q.topRightCorner<3, 1>();
    auto cost = [&](const Eigen::Vector3d& x) { return std::max(0.0, x.dot(a * x) + 2.0 * b.dot(x) + q(3, 3)); };
    const double scale = a.norm();
    Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
    if (scale > 0 && std::abs(a.determinant()) > 1e-10 * scale * scale * scale) {
      const Eigen::Vector3d x = lu.solve(-b);
      // Keep the optimum near the edge (a far optimum means a nearly flat quadric).
      const double len = (pos_[u] - pos_[v]).norm();
      if (x.allFinite() && (x - 0.5 * (pos_[u] + pos_[v])).norm() <= 2.0 * len + 1e-12) {
        *best = x;
        return cost(x);
      }
    }
    const Eigen::Vector3d cands[3] = {pos_[u], pos_[v], 0.5 * (pos_[u] + pos_[v])};
    double bc = std::numeric_limits<double>::infinity();
    for (const auto& c : cands) {
      const double k = cost(c);
      if (k < bc) bc = k, *best = c;
    }
    return bc;
  }

  void Push(int u, int v) {
    Eigen::Vector3d x;
    const double c = Placement(u, v, &x);
    heap_.push({c, u, v, version_[u], version_[v]});
  }

  void Neighbours(int u, std::vector<int>* out) const {
    out->clear();
    for (int f : vfaces_[u]) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k)
        if (faces_[f](k) != u) out->push_back(faces_[f](k));
    }
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }

  bool TryCollapse(int u, int v) {
    Eigen::Vector3d x;
    Placement(u, v, &x);
    // Link condition: common neighbours = vertices opposite the edge in its faces.
    Neighbours(u, &nu_);
    Neighbours(v, &nv_);
    common_.clear();
    std::set_intersection(nu_.begin(), nu_.end(), nv_.begin(), nv_.end(), std::back_inserter(common_));
    int edge_faces = 0;
    for (int f : vfaces_[u]) {
      if (!face_alive_[f]) continue;
      const auto& t = faces_[f];
      if (t(0) == v || t(1) == v || t(2) == v) ++edge_faces;
    }
    if (edge_faces == 0 || static_cast<int>(common_.size()) != edge_faces) return false;
    // No face may flip or collapse to a sliver.
    for (int w : {u, v}) {
      for (int f : vfaces_[w]) {
        if (!face_alive_[f]) continue;
        const auto& t = faces_[f];
        if ((t(0) == u || t(1) == u || t(2) == u) && (t(0) == v || t(1) == v || t(2) == v)) continue;
        const Eigen::Vector3d before = FaceNormal(f);
        Eigen::Vector3d p[3];
        for (int k = 0; k < 3; ++k) p[k] = t(k) == w ? x : pos_[t(k)];
        const Eigen::Vector3d after = (p[1] - p[0]).cross(p[2] - p[0]);
        const double la = after.norm(), lb = before.norm();
        if (la <= 1e-14 * (p[1] - p[0]).squaredNorm() || after.dot(before) <= 0.2 * la * lb) return false;
      }
    }
    // Collapse v into u.
    const double len2 = (pos_[v] - pos_[u]).squaredNorm();
    const double t = len2 > 0 ? std::clamp((x - pos_[u]).dot(pos_[v] - pos_[u]) / len2, 0.0, 1.0) : 0.0;
    if (has_colors_) col_[u] = (1 - t) * col_[u] + t * col_[v];
    pos_[u] = x;
    q_[u] += q_[v];
    for (int f : vfaces_[v]) {
      if (!face_alive_[f]) continue;
      auto& tri = faces_[f];
      if (tri(0) == u || tri(1) == u || tri(2) == u) {
        face_alive_[f] = 0;
        continue;
      }
      for (int k = 0; k < 3; ++k)
        if (tri(k) == v) tri(k) = u;
      vfaces_[u].push_back(f);
    }
    vfaces_[v].clear();
    alive_[v] = 0;
    --alive_count_;
    auto& fu = vfaces_[u];
    fu.erase(std::remove_if(fu.begin(), fu.end(), [&](int f) { return !face_alive_[f]; }), fu.end());
    ++version_[u];
    Neighbours(u, &nu_);
    for (int w : nu_) Push(u, w);
    return true;
  }

  TriangleMesh Compact() const {
    std::vector<int> remap(pos_.size(), -1);
    std::vector<char> used(pos_.size(), 0);
    for (std::size_t f = 0; f < faces_.size(); ++f)
      if (face_alive_[f])
        for (int k = 0; k < 3; ++k) used[faces_[f](k)] = 1;
    int n = 0;
    for (std::size_t i = 0; i < pos_.size(); ++i)
      if (used[i]) remap[i] = n++;
    TriangleMesh out;
    out.vertices.resize(n, 3);
    if (has_colors_) out.colors.resize(n, 3);
    for (std::size_t i = 0; i < pos_.size(); ++i) {
      if (remap[i] < 0) continue;
      out.vertices.row(remap[i]) = pos_[i].transpose();
      if (has_colors_) out.colors.row(remap[i]) = col_[i].cast<float>().transpose().cwiseMax(0.f).cwiseMin(1.f);
    }
    int nf = 0;
    for (std::size_t f = 0; f < faces_.size(); ++f) nf += face_alive_[f];
    out.faces.resize(nf, 3);
    int r = 0;
    for (std::size_t f = 0; f < faces_.size(); ++f) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k) out.faces(r, k) = remap[faces_[f](k)];
      ++r;
    }
    return out;
  }

  const TriangleMesh& mesh_;
  std::vector<Eigen::Vector3d> pos_, col_;
  bool has_colors_ = false;
  std::vector<Eigen::Vector3i> faces_;
  std::vector<char> face_alive_, alive_;
  std::vector<std::vector<int>> vfaces_;
  std::vector<unsigned> version_;
  std::vector<Quadric> q_;
  int alive_count_ = 0;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> heap_;
  std::vector<int> nu_, nv_, common_;
};

}  // namespace

TriangleMesh Decimate(const TriangleMesh& mesh, int target_vertices) {
  mesh.Validate("Decimate input");
  HOI_CHECK(target_vertices >= 4, "Decimate: target must be >= 4 vertices, got {}", target_vertices);
  if (mesh.NumVertices() <= target_vertices) return mesh;
  Decimator d(mesh);
  return d.Run(target_vertices);
}

}  // namespace hoi::mesh
