#pragma once
// Human–object collision (docs/metrics.md §3): FCL intersection pre-check and the
// sample-based inside-depth, both directions, divided by the object Size.

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sdf_grid.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::metrics {

// Intersecting triangle pairs of two meshes given in the same frame (FCL, AABB trees).
struct IntersectionCheck {
  int intersecting_pairs = 0;              // pairs found (capped at max_pairs)
  bool truncated = false;                  // the cap was reached: more pairs may exist
  std::vector<std::pair<int, int>> pairs;  // (face of a, face of b)
};
IntersectionCheck IntersectMeshes(const mesh::TriangleMesh& a, const mesh::TriangleMesh& b, int max_pairs = 1000000);

// A mesh's holes: connected loops of boundary edges, as bounding spheres (metres).
struct HoleSphere {
  Eigen::Vector3d centre;
  double radius = 0;
};
std::vector<HoleSphere> FindHoles(const mesh::TriangleMesh& mesh);

struct CollisionOptions {
  int human_samples = 10000;            // area-uniform samples on the human surface
  std::uint64_t human_seed = 20250602;  // fixed sampling seed
  // Use the FCL pre-check and propagate inside/outside over sample faces that no triangle of
  // the other mesh crosses (exact for closed meshes; faces near holes are tested one by one).
  // false: one winding number per sample inside the other mesh's bounding box (reference).
  bool precheck = true;
  double hole_margin = 3.0;  // faces within margin × hole radius are tested singly
  // Also compute the paper-compatible grid value (32³ inside-only distance grids over the
  // 1.2× bounding boxes, built once per sample; costs two grids of winding numbers).
  bool grid = false;
  int grid_resolution = 32;
  double grid_padding = 1.2;
};

struct CollisionResult {
  double value = 0;              // (object_in_human_m + human_in_object_m) / Size
  double object_in_human_m = 0;  // mean over object samples of inside-depth in the human, m
  double human_in_object_m = 0;  // mean over human samples of inside-depth in the object, m
  int object_samples = 0, human_samples = 0;
  int object_samples_inside = 0, human_samples_inside = 0;
  int intersecting_pairs = -1;  // FCL pre-check (-1: not run)
  bool pairs_truncated = false;
  int winding_queries = 0;  // winding numbers evaluated (cost indicator)
  // Grid mode (options.grid): Σ over object vertices of φ_human + Σ over human vertices of
  // φ_object, metres (summed, not normalised, as the paper's loss); NaN when not computed.
  double grid_sum_m = std::numeric_limits<double>::quiet_NaN();
};

// Collision of one human (fixed, camera frame) with one canonical object moved by poses.
// The object samples are passed in (the pose evaluator's, canonical frame). Thread-safe.
class CollisionEvaluator {
 public:
  CollisionEvaluator(const mesh::TriangleMesh& human, const mesh::TriangleMesh& object_canonical,
                     const mesh::SurfaceSamples& object_samples, const CollisionOptions& options = {});
  ~CollisionEvaluator();

  // `cam_from_object` poses the canonical object; `size` is its Size in metres (> 0).
  CollisionResult Evaluate(const geometry::Sim3& cam_from_object, double size) const;

  const mesh::TriangleMesh& Human() const { return human_; }
  const geometry::MeshQuery& HumanQuery() const { return *human_query_; }
  const geometry::MeshQuery& ObjectQuery() const { return *object_query_; }  // canonical frame

 private:
  mesh::TriangleMesh human_, object_;
  mesh::SurfaceSamples human_samples_, object_samples_;
  std::unique_ptr<geometry::MeshQuery> human_query_, object_query_;
  std::unique_ptr<geometry::InsideDistanceGrid> human_grid_, object_grid_;  // grid mode
  std::vector<int> human_welded_, object_welded_;                           // WeldedVertexIds
  std::vector<HoleSphere> human_holes_, object_holes_;                      // human: camera frame; object: canonical
  CollisionOptions options_;
};

}  // namespace hoi::metrics
