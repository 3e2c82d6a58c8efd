#pragma once
// Pinhole camera in the OpenCV convention: x right, y down, z forward; pixel = K·(x/z, y/z)
// with pixel centres at integer coordinates (pixel (0,0) covers [-0.5, 0.5)²).

#include <filesystem>
#include <nlohmann/json.hpp>

#include "hoi/geometry/sim3.h"

namespace hoi::camera {

struct PinholeCamera {
  int width = 0, height = 0;  // image size, pixels
  double fx = 0, fy = 0;      // focal lengths, pixels
  double cx = 0, cy = 0;      // principal point, pixels (integer = pixel centre)
  Eigen::Matrix3d cam_from_world_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d cam_from_world_translation = Eigen::Vector3d::Zero();  // metres

  Eigen::Matrix3d K() const;
  // world → camera frame.
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& x_in_world) const;
  geometry::Points ToCamera(const geometry::Points& x_in_world) const;
  // Projects a world point; the camera-frame depth z (metres) is returned through `depth`.
  Eigen::Vector2d Project(const Eigen::Vector3d& x_in_world, double* depth = nullptr) const;
  // Projects N world points (N×3) to N×2 pixel coordinates; camera-frame z (N) through `depth`.
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> ProjectPoints(const geometry::Points& x_in_world,
                                                                          Eigen::VectorXd* depth = nullptr) const;
  // World point at pixel `px` with camera-frame depth z (metres).
  Eigen::Vector3d Unproject(const Eigen::Vector2d& px, double depth) const;
  // The same camera for an image resized so its longer side is `long_side` pixels
  // (width/height rounded; K scaled per axis with the integer-centre convention:
  // c' = (c + 0.5)·s − 0.5).
  PinholeCamera Rescaled(int long_side) const;
  void Validate(const std::string& what) const;  // finite, positive focal and size
};

// From `calibration.json` ({"K": 3×3}) and optional `extrinsic.json`
// ({"rotation": 3×3, "translation": 3}, world→camera); errors name the file and key.
PinholeCamera CameraFromCalibration(const std::filesystem::path& calibration_json,
                                    const std::filesystem::path& extrinsic_json, int width, int height);
// From Open3DHOI `smplx_parameters.json` content (`focal`, `princpt`), identity extrinsic.
PinholeCamera CameraFromSmplxParameters(const nlohmann::json& params, int width, int height,
                                        const std::string& what = "smplx_parameters.json");
nlohmann::json CameraToJson(const PinholeCamera& camera);
PinholeCamera CameraFromJson(const nlohmann::json& j);

}  // namespace hoi::camera
