#pragma once
// CPU differentiable rasterizer for 3D Gaussians (EWA splatting, as 3D Gaussian Splatting):
// Σ2D = J·W·Σ·Wᵀ·Jᵀ + 0.3·I px², tiles of 16×16 px, per-tile lists in CAMERA-SPACE z order
// (double; a float32 NDC depth collapses at 25–29 m), front-to-back compositing with
// alpha = min(0.99, opacity·exp(-½dᵀΣ2D⁻¹d)), contributions with alpha < 1/255 skipped and
// early termination once transmittance would fall below 1e-4 — identical in forward and
// backward. Outputs (black background):
//   colour C = Σ c_i α_i T_i (RGB), alpha A = 1 − Π(1 − α_i), depth D = Σ z_i α_i T_i
//   (un-normalised expected camera z, metres; D/A is the mean depth of covered pixels).
// Pixel centres at integer coordinates (OpenCV convention, see PinholeCamera).

#include <memory>
#include <opencv2/core.hpp>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/splat/gaussians.h"

namespace hoi {
class ThreadPool;
}

namespace hoi::splat {

struct RasterSettings {
  bool double_precision = false;  // per-pixel arithmetic in double (gradient checks); float otherwise
  double low_pass = 0.3;          // px², added to the diagonal of Σ2D
  double near_plane = 0.01;       // metres; Gaussians with camera z below are culled
  double alpha_max = 0.99;
  double alpha_min = 1.0 / 255.0;
  double transmittance_min = 1e-4;
  // Use the AVX2 / AVX-512VL builds of the per-pixel kernels where the CPU has them (x86-64).
  // All builds give bit-identical images and gradients (no FMA contraction); false forces the
  // baseline build.
  bool use_simd = true;
};

// Inputs of one render: N Gaussians with means in the WORLD frame of `camera`.
struct RasterInput {
  const Points* means = nullptr;                    // N×3, metres
  const Covariances* covariances = nullptr;         // N×6, metres², world frame
  const Eigen::VectorXd* opacity_logits = nullptr;  // N
  const Colors3* colors = nullptr;                  // N×3
  // Optional N mask: only Gaussians with include[i] != 0 are rendered (e.g. human only).
  const std::vector<std::uint8_t>* include = nullptr;
};

// Images of a render. Type CV_32F (float mode) or CV_64F (double mode).
struct RenderImages {
  cv::Mat color;  // H×W×3
  cv::Mat alpha;  // H×W
  cv::Mat depth;  // H×W, metres (un-normalised, see above)
};

// Gradients of a scalar loss w.r.t. the inputs of RasterInput (zero rows for excluded or
// culled Gaussians).
struct RasterGradients {
  Points means;             // N×3
  Covariances covariances;  // N×6 (w.r.t. the stored entries)
  Eigen::VectorXd opacity_logits;
  Colors3 colors;
};

class GaussianRasterizer {
 public:
  // `pool` may be null (single-threaded); it must outlive the rasterizer.
  explicit GaussianRasterizer(ThreadPool* pool = nullptr, RasterSettings settings = {});
  ~GaussianRasterizer();
  GaussianRasterizer(GaussianRasterizer&&) noexcept;
  GaussianRasterizer& operator=(GaussianRasterizer&&) noexcept;

  // Renders and keeps what Backward needs (until the next Forward).
  RenderImages Forward(const camera::PinholeCamera& camera, const RasterInput& input);
  // Gradients from dL/dcolour (H×W×3), dL/dalpha (H×W), dL/ddepth (H×W) of the last
  // Forward; any may be empty (= zero). Types as the render (CV_32F / CV_64F).
  RasterGradients Backward(const cv::Mat& d_color, const cv::Mat& d_alpha, const cv::Mat& d_depth);

  const RasterSettings& Settings() const { return settings_; }
  // Statistics of the last Forward: Gaussians visible, tile-list entries.
  int NumVisible() const;
  std::size_t NumTileEntries() const;

 private:
  struct State;
  ThreadPool* pool_;
  RasterSettings settings_;
  std::unique_ptr<State> state_;
};

}  // namespace hoi::splat
