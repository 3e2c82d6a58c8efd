#pragma once
// The HOI-Gaussian optimizer's settings as typed options (after Ceres's Solver::Options): one
// nested struct per section of the JSON configuration (resources/optimizer/default.json, the
// run-record format), with the built-in defaults as member initialisers, a strict JSON reader,
// a writer whose output reads back to equal options, and IsValid.
//
// Two kinds of settings are kept apart:
// - OptimizerOptions: everything that changes the result. Its ToJson() is the run's identity
//   (hoi-optimize matches a resumed run by it) and is what result.json and the store record.
// - ExecutionOptions: how the work is run (threads). The result does not depend on it (the
//   rasterizer and the losses are thread-count independent; tests check it), so a run resumed
//   with another --jobs, or on another machine, continues the same run.
// The JSON file format keeps "threads" at the top level; FromJson/ExecutionFromJson split it.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace hoi {
class ThreadPool;
}  // namespace hoi

namespace hoi::splat {

struct OptimizerOptions {
  int image_long_side = 256;  // working image's long side, pixels (>= 16)
  std::uint64_t seed = 1;     // object Gaussian sampling

  struct Iterations {
    int stage1 = 100;     // render terms only
    int stage2 = 60;      // render + HOI terms
    int pose_warmup = 0;  // leading stage-1 iterations that fit only opacities and colours
  } iterations;

  struct Init {
    int object_gaussians = 4000;
    std::string object_source = "samples";  // "samples" (area-uniform) or "vertices"
    int knn = 3;                            // neighbours for the initial Gaussian size
    double human_sigma2_factor = 0.1;       // Σ = factor · (mean k-NN distance)² · I
    double object_sigma2_factor = 1.0;
    double opacity = 0.1;            // initial opacity, (0, 1)
    double backface_opacity = 1e-5;  // of object Gaussians facing away, (0, 1)
  } init;

  struct LearningRates {  // Adam steps
    double rotation = 0.01, translation = 0.01, translation_ray = 0.01, scale = 0.05;
    double opacity = 0.05, color = 0.0005, body_pose = 0.01;
  } learning_rates;

  struct Learn {  // which parameters move
    bool rotation = true, translation = true, scale = true, opacity = true, color = true;
    bool body_pose = true, body_pose_from_hoi = false;
  } learn;

  struct PerRender {  // weights of the three renders' terms
    double all, human, object;
    double operator[](int k) const { return k == 0 ? all : k == 1 ? human : object; }  // 0, 1, 2
  };
  struct RenderLoss {
    PerRender l1{0.3, 1.0, 1.0};
    PerRender mask{0.05, 0.1, 0.1};
    PerRender ssim{0.005, 0.01, 0.01};
    double centroid = 1.0, area = 1.0;
    struct Occlusion {
      bool object = true, human = false;
      int dilate_px = 1;  // >= 0
    } occlusion;
    bool along_ray = false, soft_masks = true, calibrate_spill = true;
  } render_loss;

  struct HoiLoss {
    struct Depth {
      bool enabled = true;
      double weight = 1.0, coverage = 0.5, clamp_m = 1.0;
    } depth;
    struct Collision {
      bool enabled = true;
      double weight = 0.3;
    } collision;
    struct Contact {
      bool enabled = true;
      std::string source = "predicted";  // auto, annotated, predicted, both (ResolveContactSource)
      double weight = 0.003;             // predicted region's one-way Chamfer
      struct Annotated {
        double weight = 0.01, barrier = 2.0;
        int ramp_iters = 10;
        double delta_m = 0.01;           // pseudo-Huber scale, > 0
        double closest_fraction = 0.05;  // (0, 1]
        double facing_fraction = 0.5;    // (0, 1], source both
        bool separate_ray_step = false;
      } annotated;
      struct DepthInit {  // docs/optimizer.md 8, 9
        bool enabled = true;
        double range_m = 0.6, step_m = 0.005, tolerance_m = 0.005;
        // The evidence gate (DepthMoveWarranted): applied only when the annotated parts are
        // more than min_gap_m (>= 0) from the object at the start and the move closes the gap
        // by at least min_closing (in [0, 1]) times its length. 0 and 0: every move applied.
        double min_gap_m = 0.03, min_closing = 0.3;
      } depth_init;
    } contact;
    struct PosePrior {
      double weight = 0.001;
    } pose_prior;
  } hoi_loss;

  struct ContactScore {  // the paper's contact score c = w_α·Norm(α) + w_d·Norm(d_nn) < τ
    double w_alpha = 0.2, w_d = 0.8, tau = 0.1;
    int min_part_vertices = 20;
    double max_distance_factor = 0.0;  // >= 0; 0: no distance cut
  } contact;

  struct Limits {
    double scale_ratio = 1.25;  // s within [1/r, r] of the input, >= 1
  } limits;

  // Every range rule of the fields above; on failure writes "optimizer config: <key> …" to
  // *error (when given) and returns false.
  bool IsValid(std::string* error) const;

  // Reads a complete configuration (every key present, JSON types as in default.json; numbers
  // interchange, "threads" ignored here) and checks IsValid. Throws hoi::Error starting with
  // "optimizer config: ".
  static OptimizerOptions FromJson(const nlohmann::json& config);
  // Every key but "threads"; FromJson(ToJson()) equals *this.
  nlohmann::json ToJson() const;
};

bool operator==(const OptimizerOptions& a, const OptimizerOptions& b);

struct ExecutionOptions {
  // Threads of the renders and losses when `pool` is null: 0 shares DefaultThreadPool(), 1 runs
  // on the calling thread, k > 1 makes a pool of k for the call (PoolForThreads).
  int threads = 0;
  ThreadPool* pool = nullptr;  // not owned; when set, `threads` is ignored
};
// The "threads" key of a configuration (>= 0). Throws hoi::Error.
ExecutionOptions ExecutionFromJson(const nlohmann::json& config);

}  // namespace hoi::splat
