#pragma once
// All metrics of one sample for one or more object poses (methods) against a reference pose.
// Expensive per-sample state (surface samples, BVHs, the human silhouette) is built once and
// shared by every pose evaluated. Each metric group that cannot be computed (no masks, open
// mesh, no part map, …) is reported as an error string and the other groups go on.

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/metrics/bop.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"

namespace hoi::metrics {

struct MetricOptions {
  PoseErrorOptions pose;       // Chamfer samples (10,000) and seed
  CollisionOptions collision;  // human samples (10,000), seed, FCL pre-check
  ContactOptions contact;      // mean (default) or sum over parts
  Squash squash = Squash::kTwoSigmoidMinusOne;
  int raster_threads = 1;  // rasterizer threads for the IoUs
};

// One sample. All geometry in one frame F (hoikit uses the dataset's body frame); the
// camera's cam_from_world maps F to the camera frame.
struct SampleData {
  std::string name;  // "<category>/<sample_id>"
  std::string category;
  mesh::TriangleMesh human;                       // #V×3 in F, metres
  mesh::TriangleMesh object_canonical;            // the canonical object mesh; poses map it into F
  std::shared_ptr<const body::PartMap> part_map;  // null: no contact metric
  std::optional<std::vector<int>> contact_parts;  // annotated part ids; nullopt: none recorded
  std::optional<camera::PinholeCamera> camera;    // nullopt: no IoUs
  cv::Mat human_mask, object_mask;                // CV_8UC1 0/255 of the camera size; empty: no IoUs
  // The object's symmetries (hoi-eval --symmetry): rotation errors and MSSD/MSPD respect them.
  std::optional<Symmetry> symmetry;
};

// Values of one (sample, method): metric name → value, in a fixed order of names
// (MetricNames()), plus one message per group that failed.
struct SampleMetrics {
  std::map<std::string, double> values;
  std::vector<std::string> errors;  // "<group>: <message>"
};

// Metric names in report order, with their units (docs/metrics.md).
const std::vector<std::string>& MetricNames();

class SampleEvaluator {
 public:
  // Throws hoi::Error only for an unusable sample (empty human or object mesh).
  SampleEvaluator(SampleData data, const MetricOptions& options = {});
  ~SampleEvaluator();

  // Metrics of the object at `f_from_canonical`; pose errors only when `reference` is given.
  SampleMetrics Evaluate(const geometry::Sim3& f_from_canonical, const std::optional<geometry::Sim3>& reference) const;

  const SampleData& Data() const { return data_; }
  // Size of the canonical mesh (m), or nullopt with the reason in SizeError().
  std::optional<double> CanonicalSize() const { return canonical_size_; }
  const std::string& SizeError() const { return size_error_; }

 private:
  SampleData data_;
  MetricOptions options_;
  std::optional<double> canonical_size_;
  std::string size_error_;
  std::unique_ptr<ObjectPoseEvaluator> pose_;
  std::unique_ptr<CollisionEvaluator> collision_;
  std::unique_ptr<BopEvaluator> bop_;
  cv::Mat human_silhouette_;
  std::string iou_error_;
};

}  // namespace hoi::metrics
