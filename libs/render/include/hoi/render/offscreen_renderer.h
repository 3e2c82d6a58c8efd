#pragma once
// VTK offscreen rendering of triangle meshes into RGB images (no Qt). One VTK render window
// is created per OffscreenRenderer and reused for every frame. Needs an X server at run time
// (Debian's VTK renders through GLX): run under xvfb-run when there is no display.
//
// Cameras are hoi::camera::PinholeCamera (OpenCV convention, pixel centres at integer
// coordinates); a render matches the CPU rasterizer's projection of the same camera, so a
// face id from hoi::camera::Rasterize picks what the VTK image shows.

#include <opencv2/core.hpp>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::render {

class OffscreenRenderer {
 public:
  OffscreenRenderer();
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Adds a mesh (vertices in world coordinates, metres) and returns its slot id. Vertex
  // colours are used when present, else `rgb`.
  int AddMesh(const mesh::TriangleMesh& mesh_in_world, const cv::Vec3b& rgb = {200, 200, 200});
  // Replaces the vertex positions of a slot (same vertex count; faces kept).
  void SetVertices(int slot, const geometry::Points& vertices_in_world);
  // Per-vertex colours (#V×3 in [0, 1]) of a slot; a cheap update (no geometry upload).
  void SetColors(int slot, const mesh::Colors& colors);
  // One colour for the whole slot (drops vertex colours).
  void SetUniformColor(int slot, const cv::Vec3b& rgb);
  // Extra transform applied at draw time: drawn = world_from_mesh · stored vertices.
  void SetTransform(int slot, const geometry::Sim3& world_from_mesh);
  void SetVisible(int slot, bool visible);
  void SetOpacity(int slot, double opacity);  // [0, 1]
  void SetWireframe(int slot, bool wireframe);
  // Drops every slot.
  void Clear();
  int NumSlots() const;
  void SetBackground(const cv::Vec3b& rgb);

  // Renders every visible slot seen by `camera` into an RGB CV_8UC3 image of the camera's
  // size (top row first). The vertical field of view comes from fy, the principal point
  // from (cx, cy); fx ≠ fy is approximated by fy.
  cv::Mat Render(const camera::PinholeCamera& camera);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// A camera at `eye` looking at `target` with image-up direction `up` (world frame), with a
// vertical field of view `fov_deg` and the principal point at the image centre.
camera::PinholeCamera LookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up, int width, int height,
                                   double fov_deg = 30.0);

// Axis-aligned bounds of a set of meshes (world frame, metres): centre and the radius of the
// bounding sphere of the box.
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
camera::PinholeCamera SixViewCamera(SixView view, const Bounds& bounds, int size);
// Renders the six views of a mesh (adds it to an emptied renderer). Returns 6 RGB images.
std::vector<cv::Mat> RenderSixViews(OffscreenRenderer& renderer, const mesh::TriangleMesh& mesh,
                                    int size);

// Novel views for the alignment app, about the centre of human + object, in the photo
// camera's frame: side (from +x, the camera's right), top (from above, −y) and back (from
// behind the scene, +z, looking back toward the camera).
enum class NovelView { kSide = 0, kTop, kBack };
const std::array<std::string, 3>& NovelViewNames();
camera::PinholeCamera NovelViewCamera(NovelView view, const Bounds& bounds, int width, int height);

// Tiles equally sized RGB images in a grid with `cols` columns (row-major), with `gap` pixels
// of `background` between them.
cv::Mat TileImages(const std::vector<cv::Mat>& images, int cols, int gap = 4,
                   const cv::Vec3b& background = {40, 40, 40});

}  // namespace hoi::render
