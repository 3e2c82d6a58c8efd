// Open3DHOI parameter files, back-facing flags, model path resolution.

#include <cmath>
#include <cstdlib>
#include <limits>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/json.h"

namespace hoi::body {

namespace {

const char* FindKey(const nlohmann::json& j, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    if (j.contains(k)) return k;
  }
  return nullptr;
}

// The values of the first of `keys` present, list wrapping removed (hoi/core/json.h: each
// finite; null, which writers use for NaN, refused). expected <= 0: any count; absent keys
// give `expected` zeros (or an empty vector).
Eigen::VectorXd VecN(const JsonView& j, std::initializer_list<const char*> keys, int expected, bool required) {
  const char* key = FindKey(j.json(), keys);
  if (key == nullptr) {
    if (required) j.Fail(fmt::format("missing key '{}'", *keys.begin()));
    return expected > 0 ? Eigen::VectorXd::Zero(expected) : Eigen::VectorXd();
  }
  const std::vector<double> v = ReadFlatNumbers(j.At(key), expected > 0 ? expected : -1);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::Vector3d Vec3(const JsonView& j, std::initializer_list<const char*> keys, bool required) {
  return VecN(j, keys, 3, required);
}

nlohmann::json Wrapped(const Eigen::VectorXd& v) {
  nlohmann::json row = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) row.push_back(v[i]);
  return nlohmann::json::array({row});
}

}  // namespace

SmplxParams ParamsFromJson(const nlohmann::json& j_in, const std::string& what) {
  HOI_CHECK(j_in.is_object(), "{}: expected a JSON object, got a {}", what, j_in.type_name());
  const JsonView j(j_in, what);
  SmplxParams p;
  p.root_pose = Vec3(j, {"root_pose", "global_orient"}, true);
  p.body_pose = VecN(j, {"body_pose"}, 63, true);
  p.jaw_pose = Vec3(j, {"jaw_pose"}, false);
  p.leye_pose = Vec3(j, {"leye_pose"}, false);
  p.reye_pose = Vec3(j, {"reye_pose"}, false);
  // Hands: 45 axis-angle values, or PCA coefficients (any count; checked by Forward()).
  p.lhand_pose = VecN(j, {"lhand_pose", "left_hand_pose"}, 0, false);
  p.rhand_pose = VecN(j, {"rhand_pose", "right_hand_pose"}, 0, false);
  if (p.lhand_pose.size() == 0) p.lhand_pose = Eigen::VectorXd::Zero(45);
  if (p.rhand_pose.size() == 0) p.rhand_pose = Eigen::VectorXd::Zero(45);
  p.betas = VecN(j, {"shape", "betas"}, 0, false);
  p.expression = VecN(j, {"expr", "exp", "expression"}, 0, false);
  p.transl = Vec3(j, {"transl"}, false);
  return p;
}

nlohmann::json ParamsToJson(const SmplxParams& p, const Eigen::Vector3d& cam_trans) {
  nlohmann::json j;
  j["root_pose"] = Wrapped(p.root_pose);
  j["body_pose"] = Wrapped(p.body_pose);
  j["lhand_pose"] = Wrapped(p.lhand_pose);
  j["rhand_pose"] = Wrapped(p.rhand_pose);
  j["jaw_pose"] = Wrapped(p.jaw_pose);
  j["shape"] = Wrapped(p.betas);
  j["expr"] = Wrapped(p.expression);
  if (!p.leye_pose.isZero()) j["leye_pose"] = Wrapped(p.leye_pose);
  if (!p.reye_pose.isZero()) j["reye_pose"] = Wrapped(p.reye_pose);
  if (!p.transl.isZero()) j["transl"] = Wrapped(p.transl);
  j["cam_trans"] = {cam_trans.x(), cam_trans.y(), cam_trans.z()};
  return j;
}

Eigen::Vector3d CamTranslation(const nlohmann::json& j, const std::string& what) {
  HOI_CHECK(j.is_object(), "{}: expected a JSON object, got a {}", what, j.type_name());
  return Vec3(JsonView(j, what), {"cam_trans"}, false);
}

std::vector<bool> BackFacingVertices(const mesh::TriangleMesh& mesh, const Eigen::Vector3d& eye) {
  const int nv = mesh.NumVertices();
  Points normals = Points::Zero(nv, 3);
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    const int a = mesh.faces(f, 0), b = mesh.faces(f, 1), c = mesh.faces(f, 2);
    HOI_CHECK(a >= 0 && a < nv && b >= 0 && b < nv && c >= 0 && c < nv,
              "BackFacingVertices: face {} indexes a vertex outside [0, {})", f, nv);
    const Eigen::Vector3d pa = mesh.vertices.row(a), pb = mesh.vertices.row(b), pc = mesh.vertices.row(c);
    const Eigen::RowVector3d n = (pb - pa).cross(pc - pa).transpose();  // |n| = 2·area
    normals.row(a) += n;
    normals.row(b) += n;
    normals.row(c) += n;
  }
  std::vector<bool> back(nv, false);
  for (int v = 0; v < nv; ++v) {
    const Eigen::Vector3d to_eye = eye - mesh.vertices.row(v).transpose();
    back[v] = normals.row(v).dot(to_eye.transpose()) < 0.0;
  }
  return back;
}

std::filesystem::path ResolveModelPath(const std::string& flag_value) {
  if (!flag_value.empty()) return flag_value;
  const char* env = std::getenv("HOI_SMPLX_MODEL");
  if (env != nullptr && env[0] != '\0') return env;
  HOI_THROW(
      "no SMPL-X model file given: pass --smplx-model <file.npz> or set HOI_SMPLX_MODEL "
      "(`hoi-body mannequin --out m.npz` writes a free stand-in model)");
}

}  // namespace hoi::body
