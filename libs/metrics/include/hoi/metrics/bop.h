#pragma once
// BOP-style object-pose errors (docs/metrics.md §2b): ADD, ADD-S, MSSD and MSPD over the
// canonical mesh's vertices, and the rotation error modulo the object's symmetries, with
// symmetries read from a file (`hoi-eval --symmetry FILE`). Metres inside, cm / px / degrees
// in the results.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/sim3.h"

namespace hoi::metrics {

// Symmetries of an object in its canonical frame, about the canonical vertex centroid c:
// x ↦ c + S·(x − c) for each S. A continuous symmetry is an axis (through c) with every angle.
struct Symmetry {
  std::vector<Eigen::Matrix3d> rotations;  // discrete set (the identity is implied)
  std::optional<Eigen::Vector3d> axis;     // continuous: unit axis, canonical frame
};

// The symmetry file: {"<category>" or "<category>/<sample_id>": entry}, an entry being
// {"axis": [x, y, z]} (continuous), {"axis": [x, y, z], "order": n} (n-fold: rotations by
// 2πk/n), or {"rotations": [3×3, …]}. A sample's own key wins over its category's. Throws
// hoi::Error naming the file and the key for anything malformed (non-unit axes are normalised;
// a matrix that is not a rotation is refused).
std::map<std::string, Symmetry> ReadSymmetries(const std::filesystem::path& path);
const Symmetry* FindSymmetry(const std::map<std::string, Symmetry>& symmetries, const std::string& sample,
                             const std::string& category);

// The rotations MSSD/MSPD minimise over: identity, the discrete set, and for an axis
// `continuous_steps` rotations about it (BOP discretises the same way).
std::vector<Eigen::Matrix3d> SymmetryRotations(const Symmetry* symmetry, int continuous_steps = 360);

// Rotation error modulo the symmetry, degrees: min over S of the angle of R_p·(R_g·S)ᵀ; for an
// axis a exactly the angle between a and R_gᵀ·R_p·a.
double SymmetricRotationDeg(const Eigen::Matrix3d& pred, const Eigen::Matrix3d& ref, const Symmetry* symmetry);

struct BopErrors {
  double add_cm = 0;              // mean over vertices of ‖P(x) − G(x)‖
  double adds_cm = 0;             // mean over vertices of min_y ‖P(x) − G(y)‖ (symmetry-agnostic)
  double mssd_cm = 0;             // min over symmetries of max over vertices of ‖P(x) − G(S(x))‖
  double diameter_cm = 0;         // largest distance between two vertices of the posed reference (≥ 1e-9)
  std::optional<double> mspd_px;  // the same in pixels (with a camera)
  double rotation_sym_deg = 0;    // SymmetricRotationDeg
};

// Per canonical object: the vertices and a KD-tree over them, built once.
class BopEvaluator {
 public:
  // `vertices` #V×3 canonical, metres; at most 20,000 are used (every k-th) to bound the cost.
  explicit BopEvaluator(const geometry::Points& vertices);
  ~BopEvaluator();
  // `camera`: cam_from_world maps the poses' frame to the camera (nullopt: no MSPD).
  BopErrors Evaluate(const geometry::Sim3& pred, const geometry::Sim3& ref, const Symmetry* symmetry,
                     const std::optional<camera::PinholeCamera>& camera) const;

 private:
  geometry::Points vertices_;
  Eigen::Vector3d centroid_;
  double canonical_diameter_ = 0;
  std::unique_ptr<geometry::KdTree> tree_;
};

// BOP's thresholds: MSSD at 0.05, 0.10, …, 0.50 of the object diameter; MSPD at 5, 10, …, 50 px.
const std::vector<double>& MssdThresholds();  // fractions of the diameter
const std::vector<double>& MspdThresholds();  // pixels

}  // namespace hoi::metrics
