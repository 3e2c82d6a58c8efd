#include "hoi/camera/pinhole_camera.h"

#include <algorithm>
#include <cmath>

#include "hoi/core/error.h"
#include "hoi/core/file.h"

namespace hoi::camera {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Unwraps singleton lists ([[a, b]] → [a, b], [x] → x) as Open3DHOI writes some values.
const json& Unwrap(const json& j) {
  const json* p = &j;
  while (p->is_array() && p->size() == 1 && (*p)[0].is_array()) p = &(*p)[0];
  return *p;
}

double Number(const json& j, const std::string& what, const std::string& key) {
  const json& v = (j.is_array() && j.size() == 1) ? j[0] : j;
  if (!v.is_number()) HOI_THROW("{}: key '{}' must be a number, got {}", what, key, v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) HOI_THROW("{}: key '{}' is not finite ({})", what, key, d);
  return d;
}

// A JSON number that may be NaN/Infinity written as a string or null by other tools.
double FiniteEntry(const json& j, const std::string& what, const std::string& key) {
  if (j.is_number()) {
    const double d = j.get<double>();
    if (!std::isfinite(d)) HOI_THROW("{}: key '{}' has a non-finite entry ({})", what, key, d);
    return d;
  }
  HOI_THROW("{}: key '{}' has a non-numeric entry {} (NaN/Infinity are rejected)", what, key, j.dump());
}

Eigen::Matrix3d Matrix3(const json& root, const std::string& what, const std::string& key) {
  if (!root.is_object() || !root.contains(key)) HOI_THROW("{}: missing key '{}'", what, key);
  const json& m = Unwrap(root[key]);
  Eigen::Matrix3d out;
  if (m.is_array() && m.size() == 3 && m[0].is_array()) {
    for (int r = 0; r < 3; ++r) {
      if (!m[r].is_array() || m[r].size() != 3)
        HOI_THROW("{}: key '{}' must be a 3×3 matrix (row {} has the wrong shape)", what, key, r);
      for (int c = 0; c < 3; ++c) out(r, c) = FiniteEntry(m[r][c], what, key);
    }
  } else if (m.is_array() && m.size() == 9) {
    for (int i = 0; i < 9; ++i) out(i / 3, i % 3) = FiniteEntry(m[i], what, key);
  } else {
    HOI_THROW("{}: key '{}' must be a 3×3 matrix, got {}", what, key, m.dump().substr(0, 80));
  }
  return out;
}

Eigen::Vector3d Vector3(const json& root, const std::string& what, const std::string& key) {
  if (!root.is_object() || !root.contains(key)) HOI_THROW("{}: missing key '{}'", what, key);
  const json& v = Unwrap(root[key]);
  if (!v.is_array() || v.size() != 3)
    HOI_THROW("{}: key '{}' must be a list of 3 numbers, got {}", what, key, v.dump().substr(0, 80));
  return {FiniteEntry(v[0], what, key), FiniteEntry(v[1], what, key), FiniteEntry(v[2], what, key)};
}

// [a, b], [[a, b]], [[a], [b]] or a single number a (used for both).
Eigen::Vector2d Pair(const json& root, const std::string& what, const std::string& key) {
  if (!root.is_object() || !root.contains(key)) HOI_THROW("{}: missing key '{}'", what, key);
  const auto scalar = [](const json& e) -> const json& {
    const json* p = &e;
    while (p->is_array() && p->size() == 1) p = &(*p)[0];
    return *p;
  };
  const json& v = Unwrap(root[key]);
  if (scalar(v).is_number()) {
    const double d = FiniteEntry(scalar(v), what, key);
    return {d, d};
  }
  if (!v.is_array() || v.size() != 2)
    HOI_THROW("{}: key '{}' must be a list of 2 numbers, got {}", what, key, v.dump().substr(0, 80));
  return {FiniteEntry(scalar(v[0]), what, key), FiniteEntry(scalar(v[1]), what, key)};
}

}  // namespace

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d PinholeCamera::ToCamera(const Eigen::Vector3d& x_in_world) const {
  return cam_from_world_rotation * x_in_world + cam_from_world_translation;
}

geometry::Points PinholeCamera::ToCamera(const geometry::Points& x_in_world) const {
  geometry::Points out(x_in_world.rows(), 3);
  for (Eigen::Index i = 0; i < x_in_world.rows(); ++i) {
    out.row(i) = (cam_from_world_rotation * x_in_world.row(i).transpose() + cam_from_world_translation).transpose();
  }
  return out;
}

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& x_in_world, double* depth) const {
  const Eigen::Vector3d x = ToCamera(x_in_world);
  if (depth != nullptr) *depth = x.z();
  return {fx * x.x() / x.z() + cx, fy * x.y() / x.z() + cy};
}

Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> PinholeCamera::ProjectPoints(
    const geometry::Points& x_in_world, Eigen::VectorXd* depth) const {
  const geometry::Points x = ToCamera(x_in_world);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> px(x.rows(), 2);
  if (depth != nullptr) *depth = x.col(2);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    px(i, 0) = fx * x(i, 0) / x(i, 2) + cx;
    px(i, 1) = fy * x(i, 1) / x(i, 2) + cy;
  }
  return px;
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& px, double depth) const {
  const Eigen::Vector3d x_in_cam((px.x() - cx) / fx * depth, (px.y() - cy) / fy * depth, depth);
  return cam_from_world_rotation.transpose() * (x_in_cam - cam_from_world_translation);
}

PinholeCamera PinholeCamera::Rescaled(int long_side) const {
  Validate("PinholeCamera::Rescaled");
  HOI_CHECK(long_side > 0, "PinholeCamera::Rescaled: long side must be positive (got {})", long_side);
  const double s = static_cast<double>(long_side) / std::max(width, height);
  PinholeCamera out = *this;
  out.width = std::max(1, static_cast<int>(std::lround(width * s)));
  out.height = std::max(1, static_cast<int>(std::lround(height * s)));
  if (width >= height)
    out.width = long_side;
  else
    out.height = long_side;
  const double sx = static_cast<double>(out.width) / width;
  const double sy = static_cast<double>(out.height) / height;
  out.fx = fx * sx;
  out.fy = fy * sy;
  out.cx = (cx + 0.5) * sx - 0.5;
  out.cy = (cy + 0.5) * sy - 0.5;
  return out;
}

void PinholeCamera::Validate(const std::string& what) const {
  HOI_CHECK(width > 0 && height > 0, "{}: camera image size must be positive (got {}x{})", what, width, height);
  HOI_CHECK(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0,
            "{}: camera focal lengths must be positive and finite (fx = {}, fy = {})", what, fx, fy);
  HOI_CHECK(std::isfinite(cx) && std::isfinite(cy), "{}: camera principal point must be finite (cx = {}, cy = {})",
            what, cx, cy);
  HOI_CHECK(cam_from_world_rotation.allFinite() && cam_from_world_translation.allFinite(),
            "{}: camera extrinsic must be finite", what);
  const double orth =
      (cam_from_world_rotation * cam_from_world_rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  HOI_CHECK(orth < 1e-5 && cam_from_world_rotation.determinant() > 0,
            "{}: camera rotation is not a proper rotation (‖RRᵀ − I‖ = {:.3g}, det = {:.6f})", what, orth,
            cam_from_world_rotation.determinant());
}

PinholeCamera CameraFromCalibration(const fs::path& calibration_json, const fs::path& extrinsic_json, int width,
                                    int height) {
  const std::string cal_what = calibration_json.string();
  const json cal = ReadJsonFile(calibration_json);
  const Eigen::Matrix3d k = Matrix3(cal, cal_what, "K");
  HOI_CHECK(k(0, 1) == 0 && k(1, 0) == 0 && k(2, 0) == 0 && k(2, 1) == 0 && k(2, 2) == 1,
            "{}: key 'K' must be [[fx,0,cx],[0,fy,cy],[0,0,1]] (no skew)", cal_what);
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = k(0, 0);
  cam.fy = k(1, 1);
  cam.cx = k(0, 2);
  cam.cy = k(1, 2);
  HOI_CHECK(cam.fx > 0 && cam.fy > 0, "{}: key 'K' has non-positive focal lengths ({}, {})", cal_what, cam.fx, cam.fy);
  if (!extrinsic_json.empty()) {
    const std::string ext_what = extrinsic_json.string();
    const json ext = ReadJsonFile(extrinsic_json);
    cam.cam_from_world_rotation = Matrix3(ext, ext_what, "rotation");
    cam.cam_from_world_translation = Vector3(ext, ext_what, "translation");
    const Eigen::Matrix3d& r = cam.cam_from_world_rotation;
    const double orth = (r * r.transpose() - Eigen::Matrix3d::Identity()).norm();
    HOI_CHECK(orth < 1e-5 && r.determinant() > 0,
              "{}: key 'rotation' is not a proper rotation (‖RRᵀ − I‖ = {:.3g}, det = {:.6f})", ext_what, orth,
              r.determinant());
  }
  cam.Validate(cal_what);
  return cam;
}

PinholeCamera CameraFromSmplxParameters(const json& params, int width, int height, const std::string& what) {
  HOI_CHECK(params.is_object(), "{}: expected a JSON object", what);
  const Eigen::Vector2d focal = Pair(params, what, "focal");
  const Eigen::Vector2d princpt = Pair(params, what, "princpt");
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = focal.x();
  cam.fy = focal.y();
  cam.cx = princpt.x();
  cam.cy = princpt.y();
  HOI_CHECK(cam.fx > 0 && cam.fy > 0, "{}: key 'focal' must be positive (got {}, {})", what, cam.fx, cam.fy);
  cam.Validate(what);
  return cam;
}

json CameraToJson(const PinholeCamera& camera) {
  json j;
  j["width"] = camera.width;
  j["height"] = camera.height;
  j["fx"] = camera.fx;
  j["fy"] = camera.fy;
  j["cx"] = camera.cx;
  j["cy"] = camera.cy;
  json r = json::array();
  for (int i = 0; i < 3; ++i) {
    r.push_back({camera.cam_from_world_rotation(i, 0), camera.cam_from_world_rotation(i, 1),
                 camera.cam_from_world_rotation(i, 2)});
  }
  j["cam_from_world_rotation"] = r;
  j["cam_from_world_translation"] = {camera.cam_from_world_translation.x(), camera.cam_from_world_translation.y(),
                                     camera.cam_from_world_translation.z()};
  return j;
}

PinholeCamera CameraFromJson(const json& j) {
  const std::string what = "camera JSON";
  HOI_CHECK(j.is_object(), "{}: expected an object", what);
  PinholeCamera cam;
  for (const char* key : {"width", "height"}) {
    HOI_CHECK(j.contains(key) && j[key].is_number_integer(), "{}: key '{}' must be an integer", what, key);
  }
  cam.width = j["width"].get<int>();
  cam.height = j["height"].get<int>();
  for (const char* key : {"fx", "fy", "cx", "cy"}) {
    HOI_CHECK(j.contains(key), "{}: missing key '{}'", what, key);
  }
  cam.fx = Number(j["fx"], what, "fx");
  cam.fy = Number(j["fy"], what, "fy");
  cam.cx = Number(j["cx"], what, "cx");
  cam.cy = Number(j["cy"], what, "cy");
  if (j.contains("cam_from_world_rotation")) cam.cam_from_world_rotation = Matrix3(j, what, "cam_from_world_rotation");
  if (j.contains("cam_from_world_translation"))
    cam.cam_from_world_translation = Vector3(j, what, "cam_from_world_translation");
  cam.Validate(what);
  return cam;
}

}  // namespace hoi::camera
