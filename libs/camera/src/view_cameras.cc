#include "hoi/camera/view_cameras.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hoi/core/error.h"

namespace hoi::camera {

PinholeCamera LookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                           int width, int height, double fov_deg) {
  Eigen::Vector3d z = target - eye;
  HOI_CHECK(z.norm() > 0, "LookAtCamera: eye equals target");
  z.normalize();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9)
    x = z.cross(Eigen::Vector3d(0, 0, 1)).norm() > 1e-9 ? z.cross(Eigen::Vector3d(0, 0, 1))
                                                        : z.cross(Eigen::Vector3d(1, 0, 0));
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fy = 0.5 * height / std::tan(0.5 * fov_deg * M_PI / 180.0);
  cam.fx = cam.fy;
  cam.cx = 0.5 * width - 0.5;
  cam.cy = 0.5 * height - 0.5;
  cam.cam_from_world_rotation.row(0) = x.transpose();
  cam.cam_from_world_rotation.row(1) = y.transpose();
  cam.cam_from_world_rotation.row(2) = z.transpose();
  cam.cam_from_world_translation = -cam.cam_from_world_rotation * eye;
  return cam;
}

Bounds MeshBounds(const std::vector<const mesh::TriangleMesh*>& meshes) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const mesh::TriangleMesh* m : meshes) {
    if (m == nullptr || m->NumVertices() == 0) continue;
    lo = lo.cwiseMin(m->vertices.colwise().minCoeff().transpose());
    hi = hi.cwiseMax(m->vertices.colwise().maxCoeff().transpose());
  }
  HOI_CHECK(lo.allFinite() && hi.allFinite(), "MeshBounds: no vertices");
  Bounds b;
  b.center = 0.5 * (lo + hi);
  b.radius = std::max(0.5 * (hi - lo).norm(), 1e-6);
  return b;
}

const std::array<std::string, 6>& SixViewNames() {
  static const std::array<std::string, 6> names = {"front", "back", "left", "right", "top", "bottom"};
  return names;
}

namespace {
constexpr double kViewFovDeg = 30.0;
// Distance at which a sphere of `radius` fills the vertical field of view with a margin.
double FramingDistance(double radius) { return 1.1 * radius / std::sin(0.5 * kViewFovDeg * M_PI / 180.0); }
}  // namespace

PinholeCamera SixViewCamera(SixView view, const Bounds& b, int size) {
  // Direction from the centre to the eye, and image-up, in the photo camera's frame.
  const Eigen::Vector3d kUp(0, -1, 0);  // −y is up in the photo
  Eigen::Vector3d to_eye(0, 0, -1), up = kUp;
  switch (view) {
    case SixView::kFront:
      to_eye = {0, 0, -1};
      up = kUp;
      break;
    case SixView::kBack:
      to_eye = {0, 0, 1};
      up = kUp;
      break;
    case SixView::kLeft:
      to_eye = {-1, 0, 0};
      up = kUp;
      break;
    case SixView::kRight:
      to_eye = {1, 0, 0};
      up = kUp;
      break;
    case SixView::kTop:
      to_eye = {0, -1, 0};
      up = {0, 0, 1};
      break;
    case SixView::kBottom:
      to_eye = {0, 1, 0};
      up = {0, 0, -1};
      break;
  }
  return LookAtCamera(b.center + FramingDistance(b.radius) * to_eye, b.center, up, size, size, kViewFovDeg);
}

const std::array<std::string, 3>& NovelViewNames() {
  static const std::array<std::string, 3> names = {"side", "top", "back"};
  return names;
}

PinholeCamera NovelViewCamera(NovelView view, const Bounds& b, int width, int height) {
  const double d = FramingDistance(b.radius) * std::max(1.0, static_cast<double>(width) / height);
  const Eigen::Vector3d kUp(0, -1, 0);
  switch (view) {
    case NovelView::kSide:
      return LookAtCamera(b.center + d * Eigen::Vector3d(1, 0, 0), b.center, kUp, width, height, kViewFovDeg);
    case NovelView::kTop:
      return LookAtCamera(b.center + d * Eigen::Vector3d(0, -1, 0), b.center, Eigen::Vector3d(0, 0, 1), width, height,
                          kViewFovDeg);
    case NovelView::kBack:
      return LookAtCamera(b.center + d * Eigen::Vector3d(0, 0, 1), b.center, kUp, width, height, kViewFovDeg);
  }
  HOI_THROW("NovelViewCamera: unknown view {}", static_cast<int>(view));
}

}  // namespace hoi::camera
