#include "hoi/metrics/object_pose.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/geometry/chamfer.h"

namespace hoi::metrics {

namespace {

std::uint64_t EdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

void CheckSim3(const geometry::Sim3& t, const char* what) {
  HOI_CHECK(t.IsValid(), "{} pose is not a valid similarity transform (scale {}, det R {})", what, t.scale,
            t.rotation.determinant());
}

}  // namespace

std::vector<int> WeldedVertexIds(const mesh::TriangleMesh& mesh) {
  const int n = mesh.NumVertices();
  double diagonal = 0;
  if (n > 0) diagonal = (mesh.vertices.colwise().maxCoeff() - mesh.vertices.colwise().minCoeff()).norm();
  const double quantum = std::max(1e-12, 1e-6 * diagonal);
  std::vector<std::array<long long, 3>> key(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    for (int k = 0; k < 3; ++k) key[v][k] = std::llround(mesh.vertices(v, k) / quantum);
  }
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) order[v] = v;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return key[a] != key[b] ? key[a] < key[b] : a < b; });
  std::vector<int> rep(static_cast<std::size_t>(n));
  for (int i = 0; i < n;) {
    int j = i;
    while (j < n && key[order[j]] == key[order[i]]) rep[order[j++]] = order[i];
    i = j;
  }
  return rep;
}

int CountBoundaryEdges(const mesh::TriangleMesh& mesh, int* non_manifold) {
  const std::vector<int> rep = WeldedVertexIds(mesh);
  std::vector<std::uint64_t> keys;
  keys.reserve(static_cast<std::size_t>(mesh.NumFaces()) * 3);
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = rep[mesh.faces(f, k)], b = rep[mesh.faces(f, (k + 1) % 3)];
      if (a != b) keys.push_back(EdgeKey(a, b));  // skip degenerate edges
    }
  }
  std::sort(keys.begin(), keys.end());
  int boundary = 0, over = 0;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1) ++boundary;
    if (j - i > 2) ++over;
    i = j;
  }
  if (non_manifold) *non_manifold = over;
  return boundary;
}

double ObjectSize(const mesh::TriangleMesh& mesh, const std::string& what) {
  HOI_CHECK(mesh.NumVertices() > 0 && mesh.NumFaces() > 0,
            "{}: empty mesh ({} vertices, {} faces); Size needs a closed mesh", what, mesh.NumVertices(),
            mesh.NumFaces());
  mesh.Validate(what);
  const int boundary = CountBoundaryEdges(mesh);
  HOI_CHECK(boundary == 0, "{}: open mesh ({} boundary edges); Size = cbrt(|volume|) needs a closed mesh", what,
            boundary);
  const double volume = mesh::SignedVolume(mesh);
  HOI_CHECK(std::isfinite(volume) && std::abs(volume) > 0, "{}: encloses no volume ({} m^3)", what, volume);
  return std::cbrt(std::abs(volume));
}

double MeanNearestDistance(const geometry::Points& from, const geometry::KdTree& to_tree) {
  HOI_CHECK(from.rows() > 0 && to_tree.Size() > 0, "MeanNearestDistance: empty point set");
  double sum = 0;
  for (Eigen::Index i = 0; i < from.rows(); ++i) {
    sum += std::sqrt(to_tree.Nearest(from.row(i).transpose()).second);
  }
  return sum / static_cast<double>(from.rows());
}

ObjectPoseEvaluator::ObjectPoseEvaluator(const mesh::TriangleMesh& canonical, const PoseErrorOptions& options,
                                         const std::string& what) {
  HOI_CHECK(canonical.NumVertices() > 0 && canonical.NumFaces() > 0,
            "{}: empty mesh ({} vertices, {} faces); pose errors need a surface", what, canonical.NumVertices(),
            canonical.NumFaces());
  canonical.Validate(what);
  HOI_CHECK(options.chamfer_samples > 0, "chamfer_samples must be positive, got {}", options.chamfer_samples);
  HOI_CHECK(mesh::SurfaceArea(canonical) > 0, "{}: zero surface area", what);
  surface_samples_ = mesh::SampleSurface(canonical, options.chamfer_samples, options.seed);
  samples_ = surface_samples_.points;
  tree_ = std::make_unique<geometry::KdTree>(samples_);
  centroid_ = canonical.VertexCentroid();
}

ObjectPoseEvaluator::~ObjectPoseEvaluator() = default;

PoseErrors ObjectPoseEvaluator::Evaluate(const geometry::Sim3& pred, const geometry::Sim3& gt) const {
  CheckSim3(pred, "predicted");
  CheckSim3(gt, "reference");
  PoseErrors e;
  e.scale = std::abs(pred.scale / gt.scale - 1.0);
  e.translation_cm = 100.0 * ((pred * centroid_) - (gt * centroid_)).norm();
  // ‖R_p·R_gᵀ − I‖_F = ‖R_p − R_g‖_F (Frobenius is invariant under rotations); the right
  // side is exactly 0 for equal rotations. Angle: ‖·‖_F = 2√2·sin(θ/2), well conditioned at 0.
  e.rotation_frobenius = (pred.rotation - gt.rotation).norm();
  e.rotation_deg = 2.0 * std::asin(std::min(1.0, e.rotation_frobenius / (2.0 * std::sqrt(2.0)))) * 180.0 / M_PI;
  // Both sets are the canonical samples S moved by a pose, so the nearest neighbour of
  // pred(x) in gt(S) is gt(nearest of gt⁻¹·pred(x) in S), at s_gt times the distance: one
  // KD-tree over S serves every pose. Identical poses give bit-identical sets, Chamfer 0.
  if (pred.scale == gt.scale && pred.rotation == gt.rotation && pred.translation == gt.translation) {
    e.chamfer_cm = 0;
  } else {
    const geometry::Points pred_in_gt = (gt.Inverse() * pred).Apply(samples_);
    const geometry::Points gt_in_pred = (pred.Inverse() * gt).Apply(samples_);
    e.chamfer_cm = 100.0 * (gt.scale * MeanNearestDistance(pred_in_gt, *tree_) +
                            pred.scale * MeanNearestDistance(gt_in_pred, *tree_));
  }
  return e;
}

RayTranslationErrors SplitTranslationAlongRay(const Eigen::Vector3d& pred_centroid, const Eigen::Vector3d& ref_centroid,
                                              const Eigen::Vector3d& camera_centre) {
  const Eigen::Vector3d ray = ref_centroid - camera_centre;
  HOI_CHECK(ray.norm() > 1e-9 && ray.allFinite(),
            "SplitTranslationAlongRay: the reference centroid is at the camera centre");
  const Eigen::Vector3d u = ray.normalized(), d = pred_centroid - ref_centroid;
  const double along = d.dot(u);
  return {100.0 * std::abs(along), 100.0 * (d - along * u).norm()};
}

PoseErrors MeshPoseErrors(const mesh::TriangleMesh& pred, const mesh::TriangleMesh& gt,
                          const PoseErrorOptions& options) {
  PoseErrors e;
  const double size_pred = ObjectSize(pred, "predicted object mesh");
  const double size_gt = ObjectSize(gt, "reference object mesh");
  e.scale = std::abs(size_pred / size_gt - 1.0);
  e.translation_cm = 100.0 * (pred.VertexCentroid() - gt.VertexCentroid()).norm();
  e.rotation_frobenius = std::numeric_limits<double>::quiet_NaN();
  e.rotation_deg = std::numeric_limits<double>::quiet_NaN();
  const auto a = mesh::SampleSurface(pred, options.chamfer_samples, options.seed);
  const auto b = mesh::SampleSurface(gt, options.chamfer_samples, options.seed + 1);
  e.chamfer_cm = 100.0 * geometry::ChamferDistance(a.points, b.points);
  return e;
}

}  // namespace hoi::metrics
