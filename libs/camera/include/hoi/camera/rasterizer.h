#pragma once
// CPU triangle rasterizer. A pixel (u, v) is covered when its centre (u, v) — integer
// coordinates — lies inside the projected triangle (top-left fill rule on shared edges, so
// a closed mesh covers every pixel exactly once); depth is perspective-correct camera z.
//
// Convention in detail:
//  - projection: (u, v) = (fx·x/z + cx, fy·y/z + cy) in double precision, camera frame
//    x right, y down, z forward; pixel (u, v) has its centre at the integer point (u, v).
//  - coverage: the centre must be strictly inside the triangle, or exactly on an edge that is
//    a "left" edge (interior towards +u) or a "top" edge (horizontal, interior towards +v).
//    Edge functions are evaluated in one canonical vertex order per edge, so two triangles
//    sharing an edge always agree: a shared edge's pixel centres go to exactly one of them.
//    Both windings are rasterized (unless cull_backfaces); zero-area triangles cover nothing.
//  - depth: camera z, interpolated as 1/z linear in screen space (perspective-correct), tested
//    in double; ties go to the earlier face (lower mesh index, then lower face index), so
//    results do not depend on the thread count.
//  - near plane: triangles are clipped against z = kNearPlaneZ (camera frame) before
//    projection; the parts behind it (and behind the camera) are dropped.
//  - work split: triangles are binned to 32×32-pixel tiles, tiles rasterized in parallel with
//    hoi::ThreadPool; each tile owns its pixels, so no locks.

#include <opencv2/core.hpp>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::camera {

// Near clipping plane of the rasterizer, metres along the camera z axis.
inline constexpr double kNearPlaneZ = 1e-4;

struct RasterBuffers {
  cv::Mat depth;        // CV_32FC1 camera-frame z of the nearest surface, metres; 0 = empty
  cv::Mat face_id;      // CV_32SC1 index of the nearest face, -1 = empty
  cv::Mat silhouette;   // CV_8UC1 0 / 255
  cv::Mat barycentric;  // CV_32FC3 perspective-correct barycentrics of the nearest face
                        // (weights of its vertices faces(f,0..2)); 0 where empty
};

struct RasterOptions {
  bool cull_backfaces = false;      // skip triangles facing away from the camera (faces are CCW
                                    // seen from outside: back = normal·(vertex − camera) >= 0)
  int num_threads = 0;              // 0: the shared pool of all cores; 1: this thread (hoi::PoolForThreads)
  bool compute_barycentric = true;  // false: RasterBuffers::barycentric stays empty (faster)
};

// Rasterizes a mesh given in world coordinates. Depth test in double precision
// (camera z), so meshes 25–30 m away with mm gaps resolve correctly.
// Throws hoi::Error when a face indexes out of range or a used vertex is not finite.
RasterBuffers Rasterize(const PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world,
                        const RasterOptions& options = {});

// Several meshes in one z-buffer; face_id then encodes (mesh index, face) through
// `mesh_id` (CV_32SC1, -1 = empty) alongside face_id (index of the face within its mesh).
struct MultiRasterBuffers : RasterBuffers {
  cv::Mat mesh_id;
};
MultiRasterBuffers RasterizeMany(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                                 const RasterOptions& options = {});

// Ambient share of RenderShaded: intensity = kAmbient + (1 − kAmbient)·|n·l|.
inline constexpr double kShadeAmbient = 0.25;

// Lambert-shaded render (headlight along the view ray plus ambient) with vertex colours (or
// `default_rgb` without them), composited over `background` (RGB CV_8UC3 of the camera size,
// or empty for black). Returns RGB CV_8UC3.
// Per pixel: colour = barycentric blend of the vertex colours (mesh without colours:
// default_rgb[mesh index], or grey 200 when the list is shorter), times the intensity
// above with n the face normal and l the unit ray from the surface point to the camera
// (two-sided); out = opacity·shaded + (1 − opacity)·background on covered pixels,
// background elsewhere. opacity in [0, 1]. Rasterizes and shades with all cores.
cv::Mat RenderShaded(const PinholeCamera& camera, const std::vector<const mesh::TriangleMesh*>& meshes,
                     const cv::Mat& background = cv::Mat(), const std::vector<cv::Vec3b>& default_rgb = {},
                     double opacity = 1.0);

// Draws the projected edges of the visible (front) faces onto `image` (RGB CV_8UC3).
// Visibility through the mesh's own depth buffer: a point of face f's edge is drawn at pixel p
// when p is empty, p shows f, or f's plane at p's centre is not behind the surface there
// (relative tolerance 1e-5). Lines are sampled at ≤ 1/2-pixel steps; `thickness` pixels wide
// (square brush). Faces with a vertex at z <= kNearPlaneZ are skipped. `image` must have the
// camera's size.
void DrawWireframe(cv::Mat& image, const PinholeCamera& camera, const mesh::TriangleMesh& mesh_in_world,
                   const cv::Vec3b& rgb, int thickness = 1);

}  // namespace hoi::camera
