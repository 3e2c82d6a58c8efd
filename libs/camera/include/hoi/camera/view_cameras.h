#pragma once
// Cameras for looking at meshes from outside the photo: a look-at camera, the bounds that frame
// a set of meshes, the six object-check views of hoi-filter and the novel views of hoi-align.
// Pure geometry (no renderer): the VTK renderer (libs/render) and the CPU rasterizer draw with
// them alike. Frames and conventions: pinhole_camera.h (x right, y down, z forward).

#include <array>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::camera {

// A camera at `eye` looking at `target` with image-up direction `up` (world frame), with a
// vertical field of view `fov_deg` and the principal point at the image centre.
PinholeCamera LookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                           int width, int height, double fov_deg = 30.0);

// Axis-aligned bounds of a set of meshes (world frame, metres): centre and the radius of the
// bounding sphere of the box. Throws hoi::Error when no mesh has a vertex.
struct Bounds {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
};
Bounds MeshBounds(const std::vector<const mesh::TriangleMesh*>& meshes);

// The six object-check views, in the frame of the photo camera (x right, y down, z forward):
// front looks along +z (as the photo does), back along −z, left from −x, right from +x, top
// from −y (above), bottom from +y.
enum class SixView { kFront = 0, kBack, kLeft, kRight, kTop, kBottom };
const std::array<std::string, 6>& SixViewNames();
// A camera framing a sphere (`bounds`) from one of the six directions, square image `size`.
PinholeCamera SixViewCamera(SixView view, const Bounds& bounds, int size);

// Novel views for the alignment app, about the centre of human + object, in the photo
// camera's frame: side (from +x, the camera's right), top (from above, −y) and back (from
// behind the scene, +z, looking back toward the camera).
enum class NovelView { kSide = 0, kTop, kBack };
const std::array<std::string, 3>& NovelViewNames();
PinholeCamera NovelViewCamera(NovelView view, const Bounds& bounds, int width, int height);

}  // namespace hoi::camera
