#pragma once
// Depth-based coarse placement of the object next to the human (Open3DHOI, appendix
// Algorithm 1), with its inconsistencies resolved (see docs/coarse.md):
//  1. back-project the depth map (monocular: metric only up to an unknown scale) under the
//     person mask at the pixels where the visible vertices of the posed human mesh project:
//     pairs (depth point S_h[i], mesh vertex H[i]);
//  2. scale s = spread(H) / spread(S_h) (spread = mean pairwise distance) and translation
//     t = mean(H) − s·mean(S_h): metric = s·depth_point + t (one trimming pass);
//  3. map the object-mask depth points with (s, t) and move the object (rotation kept; size
//     estimated from the depth points, or kept) so that its rendered visible surface matches
//     them: x/y from the mask vs the rendered silhouette centroid, z from the per-pixel depth
//     difference.
// Frames: all meshes and results in the world frame of `camera` (dataset: world = body frame
// + cam_trans, extrinsic usually identity). Units metres and pixels.

#include <opencv2/core.hpp>
#include <string>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::coarse {

enum class HumanPoints {
  kVisible,    // vertices that pass the z-buffer test of the rendered human (default)
  kFrontHalf,  // the paper's "half of the points by depth": the nearer half of the vertices
};
enum class ObjectScale {
  kDepth,  // rescale about the centroid by spread(object depth points)/spread(rendered visible
           // object points) — the paper's "Scale · Obj_init" made explicit (default)
  kKeep,   // keep the input object's size
};
enum class ScaleStatistic {
  kMeanPairwise,  // (1/N²) ΣΣ ‖p_i − p_j‖ as printed (on ≤ max_pairwise_points points)
  kRms,           // RMS distance to the centroid (ratio-equivalent to RMS pairwise distance)
};

struct CoarseOptions {
  HumanPoints human_points = HumanPoints::kVisible;
  ObjectScale object_scale = ObjectScale::kDepth;
  ScaleStatistic statistic = ScaleStatistic::kMeanPairwise;
  int max_pairwise_points = 1500;        // deterministic stride subsample for the O(N²) statistic
  double visibility_tolerance_m = 0.02;  // vertex z vs z-buffer
  double trim_factor = 3.0;              // drop pairs with residual > trim_factor · median, refit
  int refine_iterations = 6;             // object placement refinement steps
  int min_points = 30;                   // fewer human/object depth points: the sample fails
  // Object depth points whose metric camera z is farther from their median than this factor ×
  // the input object's bounding-box diagonal are dropped (mask pixels on the background, flying
  // depth pixels): no visible surface of the object spans more. 0: keep all.
  double object_depth_band = 1.0;
};

struct CoarseInput {
  camera::PinholeCamera camera;      // K, size, cam_from_world
  cv::Mat depth;                     // CV_32FC1 metres (as decoded; any global scale), 0 = none
  cv::Mat person_mask, object_mask;  // CV_8UC1 0/255, camera size
  mesh::TriangleMesh human;          // posed human, world frame
  mesh::TriangleMesh object;         // object in the input pose (rotation, scale), world frame
};

struct CoarseResult {
  geometry::Sim3 object_delta;  // world frame: coarse object = object_delta · input object
  double depth_scale = 1;       // s: metric = s · depth point + depth_translation
  Eigen::Vector3d depth_translation = Eigen::Vector3d::Zero();
  double object_scale = 1;      // factor applied to the object about its centroid
  int human_pairs = 0;          // correspondences used (after trimming)
  int object_points = 0;        // object-mask pixels with depth (inliers)
  int object_outliers = 0;      // object-mask pixels dropped as depth outliers
  int refine_steps = 0;         // refinement iterations run
  double human_residual_m = 0;  // RMS of |s·S_h + t − H| after the fit
};

// Throws hoi::Error when sizes disagree, or when fewer than min_points human pairs or object
// depth points exist (the message says which).
CoarseResult CoarseAlign(const CoarseInput& input, const CoarseOptions& options = {});

// Spread statistic of a point set (metres): see ScaleStatistic. Exposed for tests.
double Spread(const geometry::Points& points, ScaleStatistic statistic, int max_points);

// "visible"/"front_half", "keep"/"depth", "mean_pairwise"/"rms"; throws on other text.
HumanPoints ParseHumanPoints(const std::string& text);
ObjectScale ParseObjectScale(const std::string& text);
ScaleStatistic ParseScaleStatistic(const std::string& text);
std::string ToString(HumanPoints v);
std::string ToString(ObjectScale v);
std::string ToString(ScaleStatistic v);

}  // namespace hoi::coarse
