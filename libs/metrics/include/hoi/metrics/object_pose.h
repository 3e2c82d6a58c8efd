#pragma once
// Object Size and object-pose errors (docs/metrics.md §1–2). Poses are similarity
// transforms frame_from_canonical of one canonical object mesh (metres, radians).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::metrics {

// For every vertex, the smallest index of a vertex at the same position (coordinates equal
// after rounding to 1e-6 of the bounding-box diagonal): seams written with duplicated
// vertices (and their float noise) are welded.
std::vector<int> WeldedVertexIds(const mesh::TriangleMesh& mesh);

// Edges used by exactly one face after welding (0 for a closed mesh, also when its seams
// duplicate vertices). Edges used by more than two faces go to `non_manifold` when given.
int CountBoundaryEdges(const mesh::TriangleMesh& mesh, int* non_manifold = nullptr);

// Size(O) = cbrt(|signed volume|), metres. Throws hoi::Error naming `what` when the mesh is
// empty, has non-finite values, is open (boundary edges) or encloses no volume.
double ObjectSize(const mesh::TriangleMesh& mesh, const std::string& what = "object mesh");

// Mean nearest-neighbour distance from every row of `from` to the point set of `to_tree`,
// metres. Single-threaded.
double MeanNearestDistance(const geometry::Points& from, const geometry::KdTree& to_tree);

struct PoseErrors {
  double scale = 0;               // |Size_pred / Size_gt − 1| = |s_pred / s_gt − 1|
  double translation_cm = 0;      // distance between vertex centroids, cm
  double rotation_frobenius = 0;  // ‖R_pred·R_gtᵀ − I‖_F (dimensionless, in [0, 2√2])
  double rotation_deg = 0;        // geodesic angle of R_pred·R_gtᵀ, degrees
  double chamfer_cm = 0;          // BEHAVE Chamfer of the moved canonical samples, cm
};

// The centroid error split by the camera (docs/metrics.md §2): d = pred − ref (vertex
// centroids, metres), u = unit viewing ray from the camera centre through ref;
// along_ray_cm = 100·|d·u| (depth), across_ray_cm = 100·‖d − (d·u)·u‖ (image plane), so
// along² + across² = translation². Throws hoi::Error when ref is at the camera centre.
struct RayTranslationErrors {
  double along_ray_cm = 0;
  double across_ray_cm = 0;
};
RayTranslationErrors SplitTranslationAlongRay(const Eigen::Vector3d& pred_centroid, const Eigen::Vector3d& ref_centroid,
                                              const Eigen::Vector3d& camera_centre);

struct PoseErrorOptions {
  int chamfer_samples = 10000;    // area-uniform samples on the canonical mesh
  std::uint64_t seed = 20250601;  // fixed sampling seed
};

// Pose errors of one canonical object: samples are drawn once (fixed seed) on the canonical
// mesh and moved by each pose, so a pose against itself gives exactly 0 everywhere.
// Thread-safe after construction.
class ObjectPoseEvaluator {
 public:
  // Throws hoi::Error naming `what` for an empty mesh or no positive-area face.
  ObjectPoseEvaluator(const mesh::TriangleMesh& canonical, const PoseErrorOptions& options = {},
                      const std::string& what = "object mesh");
  ~ObjectPoseEvaluator();
  ObjectPoseEvaluator(ObjectPoseEvaluator&&) noexcept = default;

  // Errors of `pred` (frame_from_canonical) against `gt` (same frame). Throws on invalid Sim3.
  PoseErrors Evaluate(const geometry::Sim3& pred, const geometry::Sim3& gt) const;

  const geometry::Points& CanonicalSamples() const { return samples_; }  // N×3, metres
  const mesh::SurfaceSamples& Samples() const { return surface_samples_; }
  const Eigen::Vector3d& CanonicalCentroid() const { return centroid_; }

 private:
  mesh::SurfaceSamples surface_samples_;
  geometry::Points samples_;
  std::unique_ptr<geometry::KdTree> tree_;  // over samples_ (canonical frame)
  Eigen::Vector3d centroid_;
};

// Errors between two already-posed meshes that need no vertex correspondence: scale (from
// Size, both meshes closed), translation (vertex centroids) and a Chamfer from independent
// samples on each mesh (seeds `seed` and `seed + 1`; carries the ≈1 cm sampling noise floor).
// Rotation needs the poses and is left 0 (rotation_* = NaN).
PoseErrors MeshPoseErrors(const mesh::TriangleMesh& pred, const mesh::TriangleMesh& gt,
                          const PoseErrorOptions& options = {});

}  // namespace hoi::metrics
