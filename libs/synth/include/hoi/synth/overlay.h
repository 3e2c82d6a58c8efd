#pragma once
// Overlays of meshes on a sample's photo (for reports): each mesh is projected with the
// camera rasterizer, its silhouette tinted and outlined in its colour, with a legend.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::synth {

struct OverlayLayer {
  mesh::TriangleMesh mesh_in_world;  // world frame of the camera, metres
  cv::Vec3b rgb{255, 0, 0};
  std::string label;
  double tint = 0.25;  // opacity of the silhouette fill
};

// Returns a copy of `photo` (RGB CV_8UC3, camera size) with the layers drawn in order.
cv::Mat DrawOverlay(const cv::Mat& photo, const camera::PinholeCamera& camera, const std::vector<OverlayLayer>& layers);

// Reads a dataset sample folder's photo, camera (calibration.json + extrinsic.json) and
// cam_trans (smplx_parameters.json); `mesh_paths` are body-frame meshes (h_mesh.obj frame).
// Writes the overlay PNG/JPEG to `out`. Colours "#rrggbb"; labels may be empty.
void WriteSampleOverlay(const std::filesystem::path& sample_dir, const std::vector<std::filesystem::path>& mesh_paths,
                        const std::vector<std::string>& colors, const std::vector<std::string>& labels,
                        const std::filesystem::path& out);

// "#rrggbb" or "rrggbb" → RGB; throws hoi::Error on other text.
cv::Vec3b ParseColor(const std::string& text);

}  // namespace hoi::synth
