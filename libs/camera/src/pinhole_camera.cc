#include "hoi/camera/pinhole_camera.h"

#include <algorithm>
#include <cmath>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/json.h"

namespace hoi::camera {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Open3DHOI wraps values in one-element lists; hoi/core/json.h reads them all one way.
constexpr JsonShape kWrapped = JsonShape::kSingletonLists;

// [a, b], [[a, b]], [[a], [b]] or a single number a (used for both).
Eigen::Vector2d Pair(const JsonView& root, const char* key) {
  const JsonView v = root.At(key);
  const json* p = &v.json();
  while (p->is_array() && p->size() == 1) p = &(*p)[0];
  if (p->is_number()) {
    const double d = ReadFinite(v, kWrapped);
    return {d, d};
  }
  return ReadVector<2>(v, kWrapped);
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
  const Eigen::Matrix3d k = ReadMatrix<3, 3>(JsonView(cal, cal_what).At("K"), kWrapped);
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
    const JsonView ext_view(ext, ext_what);
    cam.cam_from_world_rotation = ReadMatrix<3, 3>(ext_view.At("rotation"), kWrapped);
    cam.cam_from_world_translation = ReadVector<3>(ext_view.At("translation"), kWrapped);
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
  const JsonView view(params, what);
  const Eigen::Vector2d focal = Pair(view, "focal");
  const Eigen::Vector2d princpt = Pair(view, "princpt");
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
  const JsonView view(j, what);
  cam.fx = ReadFinite(view.At("fx"), kWrapped);
  cam.fy = ReadFinite(view.At("fy"), kWrapped);
  cam.cx = ReadFinite(view.At("cx"), kWrapped);
  cam.cy = ReadFinite(view.At("cy"), kWrapped);
  if (view.Has("cam_from_world_rotation")) {
    cam.cam_from_world_rotation = ReadMatrix<3, 3>(view.At("cam_from_world_rotation"), kWrapped);
  }
  if (view.Has("cam_from_world_translation")) {
    cam.cam_from_world_translation = ReadVector<3>(view.At("cam_from_world_translation"), kWrapped);
  }
  cam.Validate(what);
  return cam;
}

}  // namespace hoi::camera
