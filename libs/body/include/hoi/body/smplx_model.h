#pragma once
// SMPL-X body model: .npz loading, linear blend skinning forward pass, Open3DHOI parameter
// files. Frames: the model's own (+x = body's left, +y up, +z forward), metres.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi {
class NpzFile;
}

namespace hoi::body {

using geometry::Faces;
using geometry::Points;

constexpr int kNumJoints = 55;  // root, 21 body, jaw, 2 eyes, 2 × 15 hand joints
constexpr int kNumBodyJoints = 21;
constexpr int kNumHandJoints = 15;

// The 55 SMPL-X joint names in index order ("pelvis", "left_hip", ..., "right_thumb3").
const std::vector<std::string>& JointNames();
// Parent of each of the 55 joints in the real SMPL-X tree (-1 for the pelvis).
const std::vector<int>& SmplxParents();

// Inputs of one forward pass. Sizes: body_pose 63, hands 45 (full axis-angle) or the number
// of PCA components; betas / expression any length up to the model's columns.
struct SmplxParams {
  Eigen::Vector3d root_pose = Eigen::Vector3d::Zero();    // axis-angle, radians
  Eigen::VectorXd body_pose = Eigen::VectorXd::Zero(63);  // joints 1..21
  Eigen::Vector3d jaw_pose = Eigen::Vector3d::Zero();
  Eigen::Vector3d leye_pose = Eigen::Vector3d::Zero();
  Eigen::Vector3d reye_pose = Eigen::Vector3d::Zero();
  Eigen::VectorXd lhand_pose = Eigen::VectorXd::Zero(45);
  Eigen::VectorXd rhand_pose = Eigen::VectorXd::Zero(45);
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(10);
  Eigen::VectorXd expression = Eigen::VectorXd::Zero(10);
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();  // metres, added after LBS
};

struct ForwardOptions {
  bool use_pca = false;           // hands given as PCA coefficients
  bool flat_hand_mean = false;    // false: add hands_mean (Open3DHOI's setting)
  bool pose_blend_shapes = true;  // apply posedirs
  bool keep_rest = false;         // also fill SmplxOutput::rest_vertices / rest_joints (for gradients)
};

struct SmplxOutput {
  Points vertices;                                                  // #V×3, metres
  Points joints;                                                    // 55×3 posed joints, metres
  Points landmarks;                                                 // #L×3 barycentric landmarks (may be 0 rows)
  Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor> full_pose;  // final axis-angles
  std::vector<Eigen::Matrix4d> joint_transforms;                    // 55 world-from-rest transforms A_j (+transl)
  // Only with ForwardOptions::keep_rest (else 0 rows): the blend-shaped rest vertices before
  // skinning (template + shape + expression + pose blend shapes, #V×3) and the shaped rest
  // joints J (55×3), metres; vertices = Σ_j w_ij·A_j·[rest_i; 1].
  Points rest_vertices;
  Points rest_joints;
};

class SmplxModel {
 public:
  // Loads an SMPL-X .npz (stored or deflate entries). Throws hoi::Error naming the file and
  // the key on a missing key, a wrong shape, a truncated archive or a non-zip file.
  static SmplxModel Load(const std::filesystem::path& npz_path);
  // The same from arrays already read (keys as in the file); errors name npz.Path().
  static SmplxModel FromNpz(const NpzFile& npz);

  int NumVertices() const;
  int NumShapeColumns() const;       // betas available (300 in the real file)
  int NumExpressionColumns() const;  // 100 in the real file
  const Faces& FaceIndices() const;
  const Points& Template() const;                  // v_template, #V×3
  const std::vector<int>& Parents() const;         // 55 entries, parents[0] = -1
  const Eigen::MatrixXd& SkinningWeights() const;  // #V×55
  const Eigen::MatrixXd& JointRegressor() const;   // 55×#V
  int NumLandmarks() const;                        // static landmarks (51 in the real file), may be 0
  // Rest joints J_regressor · v_template (zero shape), 55×3, metres.
  Points RestJoints() const;
  // File the model was read from.
  const std::filesystem::path& SourcePath() const;
  // Short content hash (hex) of the template, faces and weights; identifies the topology.
  std::string Fingerprint() const;

  // The forward pass (see ../shared/testdata/smplx/README.md); throws on NaN/Inf inputs or
  // wrong sizes, naming the parameter. Like the official implementation, the model arrays
  // (v_template, shapedirs, posedirs, J_regressor, weights) are used rounded to float32.
  // With use_pca the hand vectors hold the PCA coefficients (1..45, both hands the same count).
  SmplxOutput Forward(const SmplxParams& params, const ForwardOptions& options = {}) const;
  // The posed mesh of a forward pass (faces of the model, no colours).
  mesh::TriangleMesh PosedMesh(const SmplxParams& params, const ForwardOptions& options = {}) const;
  // Transposed pose blend shapes: dL/d(pose feature) = Pᵀ·g for g = dL/d(rest vertices)
  // (#V×3, row-major). Returns 486 values, joint j >= 1 at 9(j−1) + 3r + c, i.e. the entries
  // (r, c) of R_j − I in the forward pass (P as the forward pass uses it, float32-rounded).
  // Only joints 1..joints_below−1 are computed; the other entries are zero.
  Eigen::VectorXd PoseBlendTranspose(const Points& g_rest, int joints_below = kNumJoints) const;

  struct Data;  // model arrays; defined in the implementation
 private:
  std::shared_ptr<const Data> data_;
};

// Open3DHOI smplx_parameters.json (DESIGN.md keys; values may be wrapped in a list, `exp` is
// accepted for `expr`, `transl` or `cam_trans`). `cam_trans` is NOT put into transl: the
// dataset's h_mesh.obj is in the body frame; add CamTranslation() for the camera frame.
SmplxParams ParamsFromJson(const nlohmann::json& j, const std::string& what = "smplx_parameters.json");
nlohmann::json ParamsToJson(const SmplxParams& p, const Eigen::Vector3d& cam_trans);
// `cam_trans` of the file (metres), zero when absent.
Eigen::Vector3d CamTranslation(const nlohmann::json& j, const std::string& what = "smplx_parameters.json");

// Vertices facing away from a viewer at `eye` (same frame as the mesh): the area-weighted
// vertex normal n satisfies n·(eye − v) < 0. Used for the back-face opacity init.
std::vector<bool> BackFacingVertices(const mesh::TriangleMesh& mesh, const Eigen::Vector3d& eye);

// Path of the model: the explicit flag when non-empty, else $HOI_SMPLX_MODEL; throws with a
// message naming both when neither is set.
std::filesystem::path ResolveModelPath(const std::string& flag_value);

}  // namespace hoi::body
