#pragma once
// Contact distance per annotated part, the Co² score, and 34-part contact classification
// (docs/metrics.md §4–5, §8).

#include <string>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"

namespace hoi::metrics {

struct ContactOptions {
  bool sum_over_parts = false;  // false: mean over the annotated parts (default); true: sum
};

struct PartDistance {
  int part = -1;      // part id in [0, 34)
  double mean_m = 0;  // mean unsigned distance of the part's vertices to the object, m
  int vertices = 0;
};

struct ContactResult {
  double value = 0;  // (mean or sum over parts of mean_m) / Size; 0 with no parts
  double raw_m = 0;  // the same before dividing by Size, metres
  std::vector<PartDistance> parts;
};

// `human_vertices_in_query` (#V×3) are the human's vertices in the frame of `object_query`;
// distances found there are multiplied by `distance_scale` (the object's pose scale when the
// query is in the canonical object frame, else 1). `parts` are part ids (duplicates ignored).
// Throws when the part map's vertex count differs from the human's, a part id is out of
// range, an annotated part has no vertices, or size <= 0.
ContactResult ContactDistance(const geometry::Points& human_vertices_in_query, const body::PartMap& part_map,
                              const std::vector<int>& parts, const geometry::MeshQuery& object_query,
                              double distance_scale, double size, const ContactOptions& options = {});

// Squash of the Co² score. kTwoSigmoidMinusOne: 2σ(x) − 1 (0 → 0); kSigmoid: σ(x) (paper's
// literal formula, 0 → 0.5); kNone: identity.
enum class Squash { kNone, kSigmoid, kTwoSigmoidMinusOne };
double ApplySquash(double x, Squash squash);
// "none", "sigmoid", "2sigmoid-1" (also "2s-1"); throws on anything else.
Squash ParseSquash(const std::string& name);
std::string SquashName(Squash squash);
// Co² = squash(collision) + squash(contact).
double Co2(double collision, double contact, Squash squash = Squash::kTwoSigmoidMinusOne);

// Multi-label contact classification over the 34 parts, over a set of samples.
struct ContactClassification {
  int samples = 0;
  long true_positives = 0, false_positives = 0, false_negatives = 0, true_negatives = 0;
  double micro_f1 = 0;      // 2TP / (2TP + FP + FN); 1 when TP + FP + FN = 0
  double hamming_loss = 0;  // (FP + FN) / (samples · 34)
  double jaccard = 0;       // mean over samples of |P ∩ G| / |P ∪ G|; a sample with P = G = ∅ counts 1
};
// predicted[i], truth[i]: part ids of sample i (duplicates ignored). Throws on size mismatch,
// no samples, or an id outside [0, 34).
ContactClassification ClassifyContacts(const std::vector<std::vector<int>>& predicted,
                                       const std::vector<std::vector<int>>& truth);

// Per-vertex contact of a human with an object posed in the same frame (docs/metrics.md §8,
// per-vertex labels): vertex i is in contact when its unsigned distance to the object's surface
// is at most `threshold_m` (metres) or it lies inside the object (winding number > 0.5).
// `human_vertices` #V×3; the result has #V entries. Throws when threshold_m < 0 or not finite.
std::vector<bool> GeometricContactVertices(const geometry::Points& human_vertices, const geometry::MeshQuery& object,
                                           double threshold_m);

// DECO's geodesic error of per-vertex contact labels (docs/metrics.md §8), distances over the
// human mesh's surface by fast marching (geometry::FastMarchingDistances: exact on a flat mesh from one source,
// within 1.3 % of the great circle on an icosphere), metres. With P the predicted and G the true
// contact vertices:
//   predicted_m = mean over p ∈ P of the distance from p to the nearest vertex of G (DECO's figure:
//                 how far the false positives lie from the true contact);
//   missed_m    = mean over g ∈ G of the distance from g to the nearest vertex of P (the other
//                 direction: how far the misses lie from the predicted contact).
// Empty sets, as DECO's evaluation: an empty set is replaced by every vertex of the mesh, so
// G = ∅ gives predicted_m = 0 and missed_m = the mean distance of all vertices to P; P = ∅ gives
// predicted_m = the mean distance of all vertices to G and missed_m = 0; P = G = ∅ gives 0 and 0.
// Vertices with no path to the other set (another connected component of the mesh) are left out
// of the mean and counted in `unreachable`; a mean over no vertex is NaN.
struct ContactGeodesicError {
  double predicted_m = 0;
  double missed_m = 0;
  int unreachable = 0;
};
// `vertices` #V×3 and `faces` of the human mesh; `predicted`, `truth` #V labels each. Throws
// hoi::Error on a label count other than #V.
ContactGeodesicError GeodesicContactError(const geometry::Points& vertices, const geometry::Faces& faces,
                                          const std::vector<bool>& predicted, const std::vector<bool>& truth);

}  // namespace hoi::metrics
