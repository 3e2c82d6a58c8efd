#pragma once
// VTK offscreen rendering of triangle meshes into RGB images (no Qt). One VTK render window
// is created per OffscreenRenderer and reused for every frame. Needs an X server at run time
// (Debian's VTK renders through GLX): run under xvfb-run when there is no display.
//
// Cameras are hoi::camera::PinholeCamera (OpenCV convention, pixel centres at integer
// coordinates); a render matches the CPU rasterizer's projection of the same camera, so a
// face id from hoi::camera::Rasterize picks what the VTK image shows. The cameras that look at
// meshes from outside the photo (look-at, six-view, novel-view) are in hoi/camera/view_cameras.h.

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/view_cameras.h"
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

// Renders the six views of a mesh (camera::SixViewCamera; adds it to an emptied renderer).
// Returns 6 RGB images in camera::SixView order.
std::vector<cv::Mat> RenderSixViews(OffscreenRenderer& renderer, const mesh::TriangleMesh& mesh, int size);

// Tiles equally sized RGB images in a grid with `cols` columns (row-major), with `gap` pixels
// of `background` between them.
cv::Mat TileImages(const std::vector<cv::Mat>& images, int cols, int gap = 4,
                   const cv::Vec3b& background = {40, 40, 40});

}  // namespace hoi::render
