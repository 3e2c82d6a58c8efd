// Open3DHOI parameter files, back-facing flags, model path resolution.

#include <cmath>
#include <cstdlib>
#include <limits>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"

namespace hoi::body {

namespace {

void Flatten(const nlohmann::json& j, std::vector<double>& out, const std::string& what, const std::string& key) {
  if (j.is_array()) {
    for (const auto& e : j) Flatten(e, out, what, key);
  } else if (j.is_number()) {
    out.push_back(j.get<double>());
  } else if (j.is_null()) {
    out.push_back(std::numeric_limits<double>::quiet_NaN());  // JSON has no NaN; null is how writers spell it
  } else {
    HOI_THROW("{}: key '{}' holds a {}, expected numbers", what, key, j.type_name());
  }
}

const char* FindKey(const nlohmann::json& j, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    if (j.contains(k)) return k;
  }
  return nullptr;
}

// Values of `key` with any list wrapping removed; every value must be finite.
std::vector<double> Values(const nlohmann::json& j, const char* key, const std::string& what) {
  std::vector<double> v;
  Flatten(j.at(key), v, what, key);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) HOI_THROW("{}: key '{}'[{}] is not a finite number", what, key, i);
  }
  return v;
}

Eigen::Vector3d Vec3(const nlohmann::json& j, std::initializer_list<const char*> keys, const std::string& what,
                     bool required) {
  const char* key = FindKey(j, keys);
  if (key == nullptr) {
    if (required) HOI_THROW("{}: missing key '{}'", what, *keys.begin());
    return Eigen::Vector3d::Zero();
  }
  const std::vector<double> v = Values(j, key, what);
  if (v.size() != 3) HOI_THROW("{}: key '{}' has {} values, expected 3", what, key, v.size());
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// expected <= 0: any count; absent keys give `expected` zeros (or an empty vector).
Eigen::VectorXd VecN(const nlohmann::json& j, std::initializer_list<const char*> keys, const std::string& what,
                     int expected, bool required) {
  const char* key = FindKey(j, keys);
  if (key == nullptr) {
    if (required) HOI_THROW("{}: missing key '{}'", what, *keys.begin());
    return expected > 0 ? Eigen::VectorXd::Zero(expected) : Eigen::VectorXd();
  }
  const std::vector<double> v = Values(j, key, what);
  if (expected > 0 && static_cast<int>(v.size()) != expected) {
    HOI_THROW("{}: key '{}' has {} values, expected {}", what, key, v.size(), expected);
  }
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

nlohmann::json Wrapped(const Eigen::VectorXd& v) {
  nlohmann::json row = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) row.push_back(v[i]);
  return nlohmann::json::array({row});
}

}  // namespace

SmplxParams ParamsFromJson(const nlohmann::json& j, const std::string& what) {
  HOI_CHECK(j.is_object(), "{}: expected a JSON object, got a {}", what, j.type_name());
  SmplxParams p;
  p.root_pose = Vec3(j, {"root_pose", "global_orient"}, what, true);
  p.body_pose = VecN(j, {"body_pose"}, what, 63, true);
  p.jaw_pose = Vec3(j, {"jaw_pose"}, what, false);
  p.leye_pose = Vec3(j, {"leye_pose"}, what, false);
  p.reye_pose = Vec3(j, {"reye_pose"}, what, false);
  // Hands: 45 axis-angle values, or PCA coefficients (any count; checked by Forward()).
  p.lhand_pose = VecN(j, {"lhand_pose", "left_hand_pose"}, what, 0, false);
  p.rhand_pose = VecN(j, {"rhand_pose", "right_hand_pose"}, what, 0, false);
  if (p.lhand_pose.size() == 0) p.lhand_pose = Eigen::VectorXd::Zero(45);
  if (p.rhand_pose.size() == 0) p.rhand_pose = Eigen::VectorXd::Zero(45);
  p.betas = VecN(j, {"shape", "betas"}, what, 0, false);
  p.expression = VecN(j, {"expr", "exp", "expression"}, what, 0, false);
  p.transl = Vec3(j, {"transl"}, what, false);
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
  return Vec3(j, {"cam_trans"}, what, false);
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
