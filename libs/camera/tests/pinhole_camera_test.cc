#include "hoi/camera/pinhole_camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace hoi::camera {
namespace {

using hoi::testing::ErrorOf;

namespace fs = std::filesystem;
using ::testing::HasSubstr;

PinholeCamera TestCamera() {
  PinholeCamera cam;
  cam.width = 800;
  cam.height = 426;
  cam.fx = 9838.867;
  cam.fy = 9800.5;
  cam.cx = 250;
  cam.cy = 221.5;
  cam.cam_from_world_rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  cam.cam_from_world_translation = Eigen::Vector3d(0.1, -0.2, 3.0);
  return cam;
}

class CameraFileTest : public ::testing::Test {
 protected:
  fs::path Write(const std::string& name, const std::string& text) {
    WriteFileAtomic(dir_ / name, text);
    return dir_ / name;
  }
  ScopedTempDir tmp_{"hoi_camera_test"};
  const fs::path dir_ = tmp_.path();
};

TEST(PinholeCameraTest, ProjectUnprojectRoundTrip) {
  const PinholeCamera cam = TestCamera();
  const Eigen::Vector3d x_in_world(0.3, -0.1, 25.0);
  double depth = 0;
  const Eigen::Vector2d px = cam.Project(x_in_world, &depth);
  const Eigen::Vector3d xc = cam.ToCamera(x_in_world);
  EXPECT_DOUBLE_EQ(depth, xc.z());
  EXPECT_NEAR(px.x(), cam.fx * xc.x() / xc.z() + cam.cx, 1e-9);
  EXPECT_NEAR(px.y(), cam.fy * xc.y() / xc.z() + cam.cy, 1e-9);
  EXPECT_LT((cam.Unproject(px, depth) - x_in_world).norm(), 1e-9);
  const Eigen::Vector3d h = cam.K() * xc;
  EXPECT_NEAR(h.x() / h.z(), px.x(), 1e-9);
  EXPECT_NEAR(h.y() / h.z(), px.y(), 1e-9);
  // The principal point is where the optical axis lands (integer = pixel centre).
  const Eigen::Vector3d on_axis = cam.Unproject(Eigen::Vector2d(cam.cx, cam.cy), 10.0);
  const Eigen::Vector3d on_axis_cam = cam.ToCamera(on_axis);
  EXPECT_NEAR(on_axis_cam.x(), 0, 1e-12);
  EXPECT_NEAR(on_axis_cam.y(), 0, 1e-12);
  // Points version agrees with the single-point one.
  geometry::Points pts(2, 3);
  pts.row(0) = x_in_world.transpose();
  pts.row(1) << -1, 2, 30;
  const geometry::Points pc = cam.ToCamera(pts);
  EXPECT_LT((pc.row(1).transpose() - cam.ToCamera(Eigen::Vector3d(-1, 2, 30))).norm(), 1e-12);
  Eigen::VectorXd z;
  const auto many = cam.ProjectPoints(pts, &z);
  ASSERT_EQ(many.rows(), 2);
  EXPECT_LT((many.row(0).transpose() - px).norm(), 1e-9);
  EXPECT_LT((many.row(1).transpose() - cam.Project(Eigen::Vector3d(-1, 2, 30))).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(z[0], depth);
}

TEST(PinholeCameraTest, RescaledUsesIntegerCentreConvention) {
  PinholeCamera cam = TestCamera();
  const PinholeCamera half = cam.Rescaled(400);
  EXPECT_EQ(half.width, 400);
  EXPECT_EQ(half.height, 213);
  EXPECT_DOUBLE_EQ(half.fx, cam.fx * 0.5);
  EXPECT_DOUBLE_EQ(half.fy, cam.fy * 0.5);
  EXPECT_DOUBLE_EQ(half.cx, (250 + 0.5) * 0.5 - 0.5);
  EXPECT_DOUBLE_EQ(half.cy, (221.5 + 0.5) * 0.5 - 0.5);
  // The image border (−0.5 in pixel coordinates) stays the border after rescaling: a point
  // projecting to the left/top border and to the right/bottom border maps to the new borders.
  for (const double u : {-0.5, 799.5}) {
    const Eigen::Vector3d x = cam.Unproject(Eigen::Vector2d(u, -0.5), 20.0);
    const Eigen::Vector2d p = half.Project(x);
    EXPECT_NEAR(p.x(), u < 0 ? -0.5 : 399.5, 1e-9);
    EXPECT_NEAR(p.y(), -0.5, 1e-9);
  }
  const Eigen::Vector3d bottom = cam.Unproject(Eigen::Vector2d(10, 425.5), 20.0);
  EXPECT_NEAR(half.Project(bottom).y(), (425.5 + 0.5) * (213.0 / 426.0) - 0.5, 1e-9);
  // Long side 2048 on the sheep camera; extrinsic kept.
  const PinholeCamera big = cam.Rescaled(2048);
  EXPECT_EQ(big.width, 2048);
  EXPECT_EQ(big.height, 1091);  // 426 · 2.56 = 1090.56
  EXPECT_DOUBLE_EQ(big.fx, cam.fx * 2.56);
  EXPECT_DOUBLE_EQ(big.fy, cam.fy * (1091.0 / 426.0));
  EXPECT_TRUE(big.cam_from_world_translation.isApprox(cam.cam_from_world_translation));
  // Portrait images: the height is the long side.
  cam.width = 300;
  cam.height = 600;
  const PinholeCamera p = cam.Rescaled(256);
  EXPECT_EQ(p.height, 256);
  EXPECT_EQ(p.width, 128);
  EXPECT_THROW(cam.Rescaled(0), hoi::Error);
}

TEST(PinholeCameraTest, ValidateRejectsBadValues) {
  PinholeCamera cam = TestCamera();
  EXPECT_NO_THROW(cam.Validate("cam"));
  PinholeCamera bad = cam;
  bad.fx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(ErrorOf([&] { bad.Validate("sample 7"); }), HasSubstr("sample 7"));
  bad = cam;
  bad.fy = -1;
  EXPECT_THROW(bad.Validate("x"), hoi::Error);
  bad = cam;
  bad.width = 0;
  EXPECT_THAT(ErrorOf([&] { bad.Validate("x"); }), HasSubstr("size"));
  bad = cam;
  bad.cam_from_world_rotation(0, 0) = 2;
  EXPECT_THAT(ErrorOf([&] { bad.Validate("x"); }), HasSubstr("rotation"));
  bad = cam;
  bad.cy = std::numeric_limits<double>::infinity();
  EXPECT_THROW(bad.Validate("x"), hoi::Error);
}

TEST(PinholeCameraTest, JsonRoundTrip) {
  const PinholeCamera cam = TestCamera();
  const nlohmann::json j = CameraToJson(cam);
  const PinholeCamera back = CameraFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(back.width, cam.width);
  EXPECT_EQ(back.height, cam.height);
  EXPECT_EQ(back.fx, cam.fx);
  EXPECT_EQ(back.fy, cam.fy);
  EXPECT_EQ(back.cx, cam.cx);
  EXPECT_EQ(back.cy, cam.cy);
  EXPECT_EQ((back.cam_from_world_rotation - cam.cam_from_world_rotation).norm(), 0.0);
  EXPECT_EQ((back.cam_from_world_translation - cam.cam_from_world_translation).norm(), 0.0);
  nlohmann::json broken = j;
  broken.erase("fx");
  EXPECT_THAT(ErrorOf([&] { CameraFromJson(broken); }), HasSubstr("'fx'"));
  broken = j;
  broken["width"] = "wide";
  EXPECT_THAT(ErrorOf([&] { CameraFromJson(broken); }), HasSubstr("'width'"));
}

TEST(PinholeCameraTest, FromSmplxParametersAcceptsListWrappedValues) {
  const nlohmann::json plain = {
      {"focal", {9838.8671875, 9838.8671875}}, {"princpt", {250.0, 221.5}}, {"cam_trans", {-0.01, 0.37, 28.5}}};
  const PinholeCamera a = CameraFromSmplxParameters(plain, 800, 426);
  EXPECT_DOUBLE_EQ(a.fx, 9838.8671875);
  EXPECT_DOUBLE_EQ(a.cy, 221.5);
  EXPECT_TRUE(a.cam_from_world_rotation.isIdentity());
  EXPECT_TRUE(a.cam_from_world_translation.isZero());
  const nlohmann::json wrapped =
      nlohmann::json::parse(R"({"focal": [[5000.0, 5100.0]], "princpt": [[120.5], [80.0]]})");
  const PinholeCamera b = CameraFromSmplxParameters(wrapped, 256, 160);
  EXPECT_DOUBLE_EQ(b.fx, 5000.0);
  EXPECT_DOUBLE_EQ(b.fy, 5100.0);
  EXPECT_DOUBLE_EQ(b.cx, 120.5);
  EXPECT_DOUBLE_EQ(b.cy, 80.0);
  EXPECT_EQ(b.width, 256);
  const nlohmann::json missing = {{"focal", {1000, 1000}}};
  const std::string msg = ErrorOf([&] { CameraFromSmplxParameters(missing, 10, 10, "s/smplx.json"); });
  EXPECT_THAT(msg, HasSubstr("s/smplx.json"));
  EXPECT_THAT(msg, HasSubstr("'princpt'"));
  const nlohmann::json nan = nlohmann::json::parse(R"({"focal": [null, 1000], "princpt": [1, 2]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromSmplxParameters(nan, 10, 10); }),
              HasSubstr("/focal/0: not a finite number (NaN/Infinity are refused), got null"));
  const nlohmann::json three = nlohmann::json::parse(R"({"focal": [1, 2, 3], "princpt": [1, 2]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromSmplxParameters(three, 10, 10); }), HasSubstr("2 numbers"));
}

TEST_F(CameraFileTest, FromCalibrationAndExtrinsic) {
  const fs::path cal = Write("calibration.json", R"({"K": [[1000, 0, 320], [0, 1100, 240.5], [0, 0, 1]]})");
  const fs::path ext =
      Write("extrinsic.json", R"({"rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "translation": [1, 2, 3]})");
  const PinholeCamera cam = CameraFromCalibration(cal, ext, 640, 480);
  EXPECT_EQ(cam.fx, 1000);
  EXPECT_EQ(cam.fy, 1100);
  EXPECT_EQ(cam.cx, 320);
  EXPECT_EQ(cam.cy, 240.5);
  // The extrinsic is applied (world → camera).
  const Eigen::Vector3d xc = cam.ToCamera(Eigen::Vector3d(1, 0, 0));
  EXPECT_LT((xc - Eigen::Vector3d(1, 3, 3)).norm(), 1e-12);
  // Without an extrinsic: identity.
  const PinholeCamera no_ext = CameraFromCalibration(cal, {}, 640, 480);
  EXPECT_TRUE(no_ext.cam_from_world_translation.isZero());
}

TEST_F(CameraFileTest, CalibrationErrorsNameFileAndKey) {
  const fs::path ext = Write("extrinsic.json", R"({"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0,0,0]})");
  const fs::path no_k = Write("cal_nok.json", R"({"k": [[1000, 0, 320], [0, 1000, 240], [0, 0, 1]]})");
  std::string msg = ErrorOf([&] { CameraFromCalibration(no_k, ext, 640, 480); });
  EXPECT_THAT(msg, HasSubstr("cal_nok.json"));
  EXPECT_THAT(msg, HasSubstr("'K'"));
  const fs::path nan = Write("cal_nan.json", R"({"K": [[NaN, 0, 320], [0, 1000, 240], [0, 0, 1]]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(nan, ext, 640, 480); }), HasSubstr("cal_nan.json"));
  const fs::path null_k = Write("cal_null.json", R"({"K": [[null, 0, 320], [0, 1000, 240], [0, 0, 1]]})");
  msg = ErrorOf([&] { CameraFromCalibration(null_k, ext, 640, 480); });
  EXPECT_THAT(msg, HasSubstr("cal_null.json: /K/0/0: not a finite number"));
  const fs::path shape = Write("cal_shape.json", R"({"K": [[1000, 0], [0, 1000]]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(shape, ext, 640, 480); }), HasSubstr("3×3"));
  const fs::path bad_json = Write("cal_bad.json", R"({"K": [[1000, 0, 320], )");
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(bad_json, ext, 640, 480); }), HasSubstr("cal_bad.json"));
  const fs::path good = Write("calibration.json", R"({"K": [[1000, 0, 320], [0, 1000, 240], [0, 0, 1]]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(dir_ / "absent.json", ext, 640, 480); }), HasSubstr("absent.json"));
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(good, dir_ / "no_ext.json", 640, 480); }), HasSubstr("no_ext.json"));
  const fs::path no_t = Write("ext_not.json", R"({"rotation": [[1,0,0],[0,1,0],[0,0,1]]})");
  msg = ErrorOf([&] { CameraFromCalibration(good, no_t, 640, 480); });
  EXPECT_THAT(msg, HasSubstr("ext_not.json"));
  EXPECT_THAT(msg, HasSubstr("'translation'"));
  const fs::path not_rot = Write("ext_rot.json", R"({"rotation": [[2,0,0],[0,1,0],[0,0,1]], "translation": [0,0,0]})");
  msg = ErrorOf([&] { CameraFromCalibration(good, not_rot, 640, 480); });
  EXPECT_THAT(msg, HasSubstr("ext_rot.json"));
  EXPECT_THAT(msg, HasSubstr("'rotation'"));
  const fs::path nan_t =
      Write("ext_nan.json", R"({"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0, "NaN", 0]})");
  EXPECT_THAT(ErrorOf([&] { CameraFromCalibration(good, nan_t, 640, 480); }),
              HasSubstr("ext_nan.json: /translation/1: not a finite number (NaN/Infinity are refused), got \"NaN\""));
}

TEST(PinholeCameraSheepTest, SheepCalibrationMatchesSmplxParameters) {
  const fs::path dir = hoi::testing::TestData("open3dhoi/sheep");
  HOI_SKIP_WITHOUT_TEST_DATA(dir / "calibration.json");
  const PinholeCamera cal = CameraFromCalibration(dir / "calibration.json", dir / "extrinsic.json", 800, 426);
  EXPECT_NEAR(cal.fx, 9838.867, 1e-3);
  EXPECT_NEAR(cal.fy, 9838.867, 1e-3);
  EXPECT_EQ(cal.cx, 250.0);
  EXPECT_EQ(cal.cy, 221.5);
  EXPECT_TRUE(cal.cam_from_world_rotation.isIdentity());
  const PinholeCamera sp = CameraFromSmplxParameters(ReadJsonFile(dir / "smplx_parameters.json"), 800, 426);
  EXPECT_EQ(sp.fx, cal.fx);
  EXPECT_EQ(sp.fy, cal.fy);
  EXPECT_EQ(sp.cx, cal.cx);
  EXPECT_EQ(sp.cy, cal.cy);
}

}  // namespace
}  // namespace hoi::camera
