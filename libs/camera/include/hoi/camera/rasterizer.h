#pragma once
// CPU triangle rasterizer. A pixel (u, v) is covered when its centre (u, v) — integer
// coordinates — lies inside the projected triangle (top-left fill rule on shared edges, so
// a closed mesh covers every pixel exactly once); depth is perspective-correct camera z.

#include <opencv2/core.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::camera {

struct RasterBuffers {
  cv::Mat depth;        // CV_32FC1 camera-frame z of the nearest surface, metres; 0 = empty
  cv::Mat face_id;      // CV_32SC1 index of the nearest face, -1 = empty
  cv::Mat silhouette;   // CV_8UC1 0 / 255
  cv::Mat barycentric;  // CV_32FC3 perspective-correct barycentrics of the nearest face
};

struct RasterOptions {
  bool cull_backfaces = false;  // skip triangles facing away from the camera
  int num_threads = 0;          // 0 = all cores
};

// Rasterizes a mesh given in world coordinates. Depth test in double precision
// (camera z), so meshes 25–30 m away with mm gaps resolve correctly.
RasterBuffers Rasterize(const PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world,
                        const RasterOptions& options = {});

// Several meshes in one z-buffer; face_id then encodes (mesh index, face) through
// `mesh_id` (CV_32SC1, -1 = empty) alongside face_id.
struct MultiRasterBuffers : RasterBuffers {
  cv::Mat mesh_id;
};
MultiRasterBuffers RasterizeMany(const PinholeCamera& camera,
                                 const std::vector<const mesh::TriangleMesh*>& meshes,
                                 const RasterOptions& options = {});

// Lambert-shaded render (headlight along the view ray plus ambient) with vertex colours (or
// `default_rgb` without them), composited over `background` (RGB CV_8UC3 of the camera size,
// or empty for black). Returns RGB CV_8UC3.
cv::Mat RenderShaded(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                     const cv::Mat& background = cv::Mat(),
                     const std::vector<cv::Vec3b>& default_rgb = {}, double opacity = 1.0);

// Draws the projected edges of the visible (front) faces onto `image` (RGB CV_8UC3).
void DrawWireframe(cv::Mat& image, const PinholeCamera& camera,
                   const mesh::TriangleMesh& mesh_in_world, const cv::Vec3b& rgb, int thickness = 1);

}  // namespace hoi::camera
