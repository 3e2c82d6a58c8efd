#include "hoi/splat/hoi_optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/thread_pool.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/geometry/sim3.h"
#include "hoi/splat/body_pose_correction.h"
#include "hoi/splat/losses.h"
#include "hoi/splat/optimizer_parts.h"
#include "hoi/splat/rasterizer.h"

namespace hoi::splat {

using nlohmann::json;

json DefaultOptimizerConfig() {
  json j = OptimizerOptions{}.ToJson();
  j["threads"] = ExecutionOptions{}.threads;
  return j;
}

ContactDepthMove ContactDepthOffset(const geometry::Points& human, const std::vector<std::vector<int>>& parts,
                                    const geometry::Points& object_points, const Eigen::Vector3d& ray, double range_m,
                                    double step_m, double tolerance_m) {
  HOI_CHECK(step_m > 0 && range_m >= 0 && tolerance_m >= 0, "ContactDepthOffset: bad grid (range {}, step {})", range_m,
            step_m);
  HOI_CHECK(object_points.rows() > 0, "ContactDepthOffset: no object points");
  for (const auto& part : parts)
    for (const int v : part) HOI_CHECK(v >= 0 && v < human.rows(), "ContactDepthOffset: vertex {} out of range", v);
  const geometry::KdTree tree(object_points);
  const int steps = static_cast<int>(std::floor(range_m / step_m + 1e-9));
  std::vector<double> offsets, energy;
  for (int k = -steps; k <= steps; ++k) {
    const double dz = k * step_m;
    // Moving the object by +dz·ray = moving the human by −dz·ray.
    double e = 0;
    int n = 0;
    for (const auto& part : parts) {
      if (part.empty()) continue;
      double best = std::numeric_limits<double>::infinity();
      for (const int v : part) {
        const Eigen::Vector3d q = human.row(v).transpose() - dz * ray;
        best = std::min(best, tree.Nearest(q).second);  // squared
      }
      e += std::sqrt(best), ++n;
    }
    if (n == 0) return {};
    offsets.push_back(dz);
    energy.push_back(e / n);
  }
  // The least move within tolerance of the best: contact on the side of the body where the
  // object already is; 0 when the parts already touch as well as they can.
  const double e_min = *std::min_element(energy.begin(), energy.end());
  ContactDepthMove move;
  move.gap_m = energy[steps];  // dz = 0
  double chosen_abs = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < offsets.size(); ++i)
    if (energy[i] <= e_min + tolerance_m && std::fabs(offsets[i]) < chosen_abs) {
      move.dz_m = offsets[i];
      move.gap_after_m = energy[i];
      chosen_abs = std::fabs(offsets[i]);
    }
  return move;
}

bool DepthMoveWarranted(const ContactDepthMove& move, double min_gap_m, double min_closing) {
  return move.dz_m != 0 && move.gap_m > min_gap_m &&
         move.gap_m - move.gap_after_m >= min_closing * std::fabs(move.dz_m);
}

std::vector<std::string> OptimizerPresetNames() {
  return {"gs-only", "gs+depth", "gs+colli", "gs+depth+colli", "full", "silhouette"};
}

json OptimizerPreset(const std::string& name) {
  auto hoi = [](bool depth, bool colli, bool contact) {
    return json{
        {"hoi_loss",
         {{"depth", {{"enabled", depth}}}, {"collision", {{"enabled", colli}}}, {"contact", {{"enabled", contact}}}}}};
  };
  if (name == "gs-only") return hoi(false, false, false);
  if (name == "gs+depth") return hoi(true, false, false);
  if (name == "gs+colli") return hoi(false, true, false);
  if (name == "gs+depth+colli") return hoi(true, true, false);
  if (name == "full") return hoi(true, true, true);
  if (name == "silhouette") {
    // PHOSA-like: silhouettes (mask L2, centroid, area) and ordinal depth + collision; no
    // colour terms, no learned appearance, no Gaussian contact.
    json j = hoi(true, true, false);
    j["render_loss"] = {{"l1", {{"all", 0.0}, {"human", 0.0}, {"object", 0.0}}},
                        {"ssim", {{"all", 0.0}, {"human", 0.0}, {"object", 0.0}}}};
    j["learn"] = {{"opacity", false}, {"color", false}};
    return j;
  }
  std::string known;
  for (const auto& n : OptimizerPresetNames()) known += (known.empty() ? "" : ", ") + n;
  HOI_THROW("unknown optimizer preset '{}' (known: {})", name, known);
}

void MergeConfig(json& base, const json& overlay, const std::string& what) {
  HOI_CHECK(overlay.is_object(), "{}: the configuration must be a JSON object", what);
  for (auto it = overlay.begin(); it != overlay.end(); ++it) {
    HOI_CHECK(base.contains(it.key()), "{}: unknown configuration key '{}'", what, it.key());
    json& b = base[it.key()];
    if (b.is_object()) {
      HOI_CHECK(it->is_object(), "{}: '{}' must be an object", what, it.key());
      MergeConfig(b, *it, what + "." + it.key());
    } else {
      const bool num_ok = b.is_number() && it->is_number();
      HOI_CHECK(num_ok || b.type() == it->type(), "{}: '{}' must be of type {} (got {})", what, it.key(), b.type_name(),
                it->type_name());
      b = *it;
    }
  }
}

void ApplyConfigSetting(json& config, const std::string& setting) {
  const auto eq = setting.find('=');
  HOI_CHECK(eq != std::string::npos && eq > 0, "--set '{}': expected key=value", setting);
  const std::string key = setting.substr(0, eq), text = setting.substr(eq + 1);
  json value;
  try {
    value = json::parse(text);
  } catch (const json::exception&) {
    value = text;
  }
  // Build the nested overlay for the dotted key and merge it (same checks as a file).
  json overlay = value;
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) overlay = json{{*it, overlay}};
  MergeConfig(config, overlay, "--set " + key);
}

std::string ResolveContactSource(const std::string& configured, bool has_annotated_parts, const std::string& what) {
  if (configured == "auto") return has_annotated_parts ? "annotated" : "predicted";
  if (configured == "predicted") return configured;
  HOI_CHECK(configured == "annotated" || configured == "both",
            "{}: hoi_loss.contact.source must be auto, annotated, predicted or both (got '{}')", what, configured);
  HOI_CHECK(has_annotated_parts,
            "{}: hoi_loss.contact.source is '{}' but there are no annotated contact parts (with a part map matching "
            "the human mesh); use 'auto' or 'predicted'",
            what, configured);
  return configured;
}

std::string OptimizerSummary::BriefReport() const {
  std::string out = fmt::format("{}", message);
  for (int k = 0; k < 2; ++k) {
    const Stage& st = stages[k];
    out += fmt::format("; stage {}: {}/{} iterations", k + 1, st.iterations, st.iterations_planned);
    if (st.iterations > 0)
      out += fmt::format(", total loss {:.6g} -> {:.6g}", st.initial_terms.at("total"), st.final_terms.at("total"));
    out += fmt::format(", {:.2f} s", st.seconds);
  }
  out += fmt::format("; contact {} ({} vertices); {:.2f} s in all", contact_source, contact_region_vertices,
                     total_seconds);
  return out;
}

json OptimizerSummary::ToJson() const {
  json j;
  j["termination"] = termination == Termination::kCompleted ? "completed" : "cancelled";
  j["message"] = message;
  j["stages"] = json::array();
  for (const Stage& st : stages)
    j["stages"].push_back({{"iterations_planned", st.iterations_planned},
                           {"iterations", st.iterations},
                           {"initial_terms", st.initial_terms},
                           {"final_terms", st.final_terms},
                           {"seconds", st.seconds}});
  j["setup_seconds"] = setup_seconds;
  j["total_seconds"] = total_seconds;
  j["num_human_gaussians"] = num_human_gaussians;
  j["num_object_gaussians"] = num_object_gaussians;
  j["contact_source"] = contact_source;
  j["contact_region_vertices"] = contact_region_vertices;
  j["depth_init_m"] = depth_init_m;
  j["depth_init_applied"] = depth_init_applied;
  j["depth_init_search"] = depth_init_searched ? json{{"proposed_m", depth_init_move.dz_m},
                                                      {"gap_m", depth_init_move.gap_m},
                                                      {"gap_after_m", depth_init_move.gap_after_m}}
                                               : json();
  j["body_pose_corrected"] = body_pose_corrected;
  return j;
}

namespace {

cv::Mat ToRgb8(const cv::Mat& color) {
  cv::Mat out;
  color.convertTo(out, CV_8UC3, 255.0);
  return out;
}

// The camera orbited by `angle` radians about the vertical (camera y) axis through `centre`.
camera::PinholeCamera OrbitCamera(const camera::PinholeCamera& cam, const Eigen::Vector3d& centre_world, double angle) {
  camera::PinholeCamera out = cam;
  const Eigen::Matrix3d r = cam.cam_from_world_rotation;
  const Eigen::Vector3d c_cam = r * centre_world + cam.cam_from_world_translation;
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // New camera frame: x' = Ryᵀ·(x_cam − c_cam) + c_cam; compose with world → camera.
  out.cam_from_world_rotation = ry.transpose() * r;
  out.cam_from_world_translation = ry.transpose() * (cam.cam_from_world_translation - c_cam) + c_cam;
  return out;
}

// Throws hoi::Error for inputs OptimizeHoi cannot use; returns the contact source to use.
std::string CheckInput(const OptimizerInput& input, const OptimizerOptions& cfg) {
  {
    std::string error;
    HOI_CHECK(cfg.IsValid(&error), "{}", error);
  }
  HOI_CHECK(!input.image.empty() && input.image.type() == CV_8UC3, "OptimizeHoi: the image must be RGB CV_8UC3");
  for (const cv::Mat* m : {&input.human_mask, &input.object_mask}) {
    HOI_CHECK(m->type() == CV_8UC1 && m->size() == input.image.size(),
              "OptimizeHoi: masks must be CV_8UC1 of the image size {}x{}", input.image.cols, input.image.rows);
  }
  HOI_CHECK(cv::countNonZero(input.object_mask) > 0, "OptimizeHoi: the object mask is empty");
  HOI_CHECK(input.human.NumVertices() > 0 && input.object.NumVertices() > 0 && input.object.NumFaces() > 0,
            "OptimizeHoi: empty human or object mesh");
  HOI_CHECK(!input.part_map || input.part_map->part_of_vertex.size() == input.human.NumVertices(),
            "OptimizeHoi: the part map has {} vertices, the human mesh {}",
            input.part_map ? input.part_map->part_of_vertex.size() : 0, input.human.NumVertices());
  HOI_CHECK(input.annotated_contact_parts.empty() || input.part_map,
            "OptimizeHoi: annotated contact parts need the part map of the human mesh");
  for (const int p : input.annotated_contact_parts)
    HOI_CHECK(p >= 0 && p < body::kNumParts, "OptimizeHoi: annotated contact part id {} is not in [0, {})", p,
              body::kNumParts);
  return ResolveContactSource(cfg.hoi_loss.contact.source, !input.annotated_contact_parts.empty(), "OptimizeHoi");
}

// The learning rates of the per-entry Adam over (ω, τ, log_s, logits, colours); τ's entries are
// 0 (τ has an Adam of its own, TranslationStep).
Eigen::VectorXd LearningRates(const OptimizerOptions& cfg, int n) {
  const int np = 7 + n + 3 * n;
  Eigen::VectorXd lr(np);
  lr.segment(0, 3).setConstant(cfg.learn.rotation ? cfg.learning_rates.rotation : 0.0);
  lr.segment(3, 3).setZero();
  lr(6) = cfg.learn.scale ? cfg.learning_rates.scale : 0.0;
  lr.segment(7, n).setConstant(cfg.learn.opacity ? cfg.learning_rates.opacity : 0.0);
  lr.segment(7 + n, 3 * n).setConstant(cfg.learn.color ? cfg.learning_rates.color : 0.0);
  return lr;
}

// The translation's Adam: one second moment for the vector (the mean square over its entries),
// so the step follows the gradient's DIRECTION. A per-entry Adam walks a direction with tiny
// but steady gradients (along the ray, where only the weak 3D terms act) at the full rate.
// separate_ray: a trusted contact region (annotated, both; hoi_loss.contact.annotated.
// separate_ray_step): the ray entry gets its own second moment, so the contact's pull along the
// ray moves the depth at up to learning_rates.translation_ray per iteration however strong the
// image-plane gradients are; the image-plane entries share theirs.
struct TranslationStep {
  Eigen::Vector3d lr = Eigen::Vector3d::Zero();
  bool separate_ray = false;
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  double v = 0, v_ray = 0;
  int steps = 0;

  void Step(const Eigen::Vector3d& g, Eigen::Ref<Eigen::Vector3d> tau) {
    constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-8;
    ++steps;
    m = b1 * m + (1 - b1) * g;
    const Eigen::Vector3d m_hat = m / (1 - std::pow(b1, steps));
    if (separate_ray) {
      v = b2 * v + (1 - b2) * g.head<2>().squaredNorm() / 2.0;
      v_ray = b2 * v_ray + (1 - b2) * g(2) * g(2);
      const double bias2 = 1 - std::pow(b2, steps);
      tau.head<2>() -= lr.head<2>().cwiseProduct(m_hat.head<2>()) / (std::sqrt(v / bias2) + eps);
      tau(2) -= lr(2) * m_hat(2) / (std::sqrt(v_ray / bias2) + eps);
    } else {
      v = b2 * v + (1 - b2) * g.squaredNorm() / 3.0;
      const double v_hat = v / (1 - std::pow(b2, steps));
      tau -= lr.cwiseProduct(m_hat) / (std::sqrt(v_hat) + eps);
    }
  }
};

// The gradient of one iteration's loss w.r.t. the parameters (ω, τ, log_s, opacity logits,
// colours; params.size() entries) and, through *g_means_out, w.r.t. the Gaussians' means (for the
// body-pose step): the three renders' backward passes (the ordinal depth's once more through the
// object-only render), the HOI terms' point gradients, chained to the object's pose. Rows
// [0, nh) of means/cov are the human, the rest the object.
Eigen::VectorXd ParameterGradient(GaussianRasterizer (&rast)[3], const RenderTermGradients& rg_out,
                                  const HoiTermGradients& hoi, const ObjectPoseParameterisation& pose,
                                  const Eigen::VectorXd& params, const Points& means, const Covariances& cov, int nh,
                                  bool along_ray, Points* g_means_out) {
  const int n = static_cast<int>(means.rows()), no = n - nh;
  const Eigen::Index np = params.size();
  Points& g_means = *g_means_out;
  g_means = Points::Zero(n, 3);
  Covariances g_cov = Covariances::Zero(n, 6);
  Eigen::VectorXd g_logits = Eigen::VectorXd::Zero(n);
  Colors3 g_colors = Colors3::Zero(n, 3);
  auto accumulate = [&](const RasterGradients& rg) {
    g_means += rg.means;
    g_cov += rg.covariances;
    g_logits += rg.opacity_logits;
    g_colors += rg.colors;
  };
  // dL/dt of the render terms alone (object Gaussians in the all and object renders).
  Eigen::Vector3d g_t_render = Eigen::Vector3d::Zero();
  const cv::Mat g_depth[3] = {cv::Mat(), hoi.depth_human, hoi.depth_object};
  for (int k = 0; k < 3; ++k) {
    const RasterGradients rg = rast[k].Backward(rg_out.color[k], rg_out.alpha[k], k == 2 ? cv::Mat() : g_depth[k]);
    accumulate(rg);
    if (k != 1) g_t_render += rg.means.bottomRows(no).colwise().sum().transpose();
  }
  if (!g_depth[2].empty() || !hoi.alpha_object.empty())
    accumulate(rast[2].Backward(cv::Mat(), hoi.alpha_object, g_depth[2]));  // ordinal depth
  g_means.bottomRows(no) += hoi.object_points;
  // Chain the object's point/covariance gradients to (ω, t, log s).
  const ObjectPoseParameterisation::Pose now = pose.Unpack(params);
  ObjectPoseParameterisation::Gradient g_pose;
  pose.AddGaussianGradients(now, means, cov, g_means, g_cov, nh, no, &g_pose);
  for (const auto& [x, g] : hoi.surface_points) pose.AddPointGradient(now, x, g, true, &g_pose);
  // Contact pulls on the object's placement (rotation, translation) only: a one-way Chamfer
  // from a body region that surrounds the object is lowered by inflating the object, so its
  // gradient never reaches the scale, which the silhouette terms set.
  if (hoi.contact_points.rows() == no)
    for (int i = 0; i < no; ++i)
      pose.AddPointGradient(now, means.row(nh + i).transpose(), hoi.contact_points.row(i).transpose(), false, &g_pose);
  // The render terms cannot tell depth from size at these distances (moving along the ray by
  // dz changes the projected size by dz/z only, which the scale explains at once); unless
  // render_loss.along_ray, their pull along the viewing ray is dropped: the depth comes from
  // the input (the coarse stage's depth map) and the 3D terms (ordinal depth, collision, contact).
  if (!along_ray) g_pose.translation -= pose.Ray() * pose.Ray().dot(g_t_render);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(np);
  grad.head<7>() = pose.ParameterGradient(params, g_pose);
  grad.segment(7, n) = g_logits;
  for (int i = 0; i < n; ++i) grad.segment(7 + n + 3 * i, 3) = g_colors.row(i).transpose();
  return grad;
}

// After a step: the scale within [1/scale_ratio, scale_ratio] of the input (one view cannot tell
// a smaller object nearer the camera from a larger one farther away); opacity logits within
// ±15 (away from exact 0/1) and colours in [0, 1], for the n Gaussians.
void ClampParameters(double scale_ratio, int n, Eigen::VectorXd* params_out) {
  Eigen::VectorXd& params = *params_out;
  const double max_log_s = std::log(scale_ratio);
  params(6) = std::clamp(params(6), -max_log_s, max_log_s);
  for (int i = 0; i < n; ++i) {
    params(7 + i) = std::clamp(params(7 + i), -15.0, 15.0);
    for (int c = 0; c < 3; ++c) params(7 + n + 3 * i + c) = std::clamp(params(7 + n + 3 * i + c), 0.0, 1.0);
  }
}

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The summary's per-stage figures from the iterations' losses (their count, the first and last
// iteration's terms) and the result's outcome; the stages' seconds are set by OptimizeHoi.
void FillSummary(const OptimizerOptions& cfg, const OptimizerResult& result, OptimizerSummary* summary) {
  const int planned[2] = {cfg.iterations.stage1, cfg.iterations.stage2};
  for (int k = 0; k < 2; ++k) {
    OptimizerSummary::Stage& stage = summary->stages[k];
    stage.iterations_planned = planned[k];
    stage.iterations = 0;
    for (const IterationLosses& rec : result.losses) {
      if (rec.stage != k + 1) continue;
      if (stage.iterations++ == 0) stage.initial_terms = rec.terms;
      stage.final_terms = rec.terms;
    }
  }
  const int done = static_cast<int>(result.losses.size()), total = planned[0] + planned[1];
  summary->termination =
      result.cancelled ? OptimizerSummary::Termination::kCancelled : OptimizerSummary::Termination::kCompleted;
  summary->message = result.cancelled ? fmt::format("cancelled before iteration {} of {}", done + 1, total)
                                      : fmt::format("all {} iterations run", total);
  summary->contact_region_vertices = result.contact_region_vertices;
  summary->depth_init_m = result.depth_init_m;
  summary->depth_init_applied = result.depth_init_applied;
  summary->depth_init_searched = result.depth_init_searched;
  summary->depth_init_move = result.depth_init_move;
  summary->total_seconds = result.seconds;
}

}  // namespace

OptimizerResult OptimizeHoi(const OptimizerInput& input, const json& config, const ProgressCallback& progress,
                            const CancelToken& cancel) {
  return OptimizeHoi(input, OptimizerOptions::FromJson(config), ExecutionFromJson(config), progress, cancel);
}

OptimizerResult OptimizeHoi(const OptimizerInput& input, const OptimizerOptions& cfg, const ExecutionOptions& execution,
                            const ProgressCallback& progress, const CancelToken& cancel) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::string contact_source = CheckInput(input, cfg);
  const bool use_region = cfg.hoi_loss.contact.enabled && contact_source != "predicted";

  std::optional<ThreadPool> owned_pool;
  ThreadPool* const pool = execution.pool ? execution.pool : PoolForThreads(execution.threads, owned_pool);
  const camera::PinholeCamera cam = input.camera.Rescaled(cfg.image_long_side);
  const cv::Size size(cam.width, cam.height);
  // Soft masks (render_loss.soft_masks): a boundary pixel's target is its foreground fraction,
  // not 0 or 1. Binarised targets bias every silhouette term at the working resolution: the
  // Gaussians' alpha falls off over about a pixel at the rim, so a hard edge pulls small
  // objects inward (tens of per cent of scale for an object 10–15 px wide) and pushes an
  // occluded object into the hidden region, where nothing holds it back.
  // Occlusion: the masks are the VISIBLE parts (the human hides part of the object and vice
  // versa), so a single-body render is compared to its mask only where the OTHER body's mask
  // (dilated by dilate_px for the resampled mask borders) does not cover the pixel; there the
  // body may or may not continue behind the occluder, which one view cannot tell. Without it
  // the object render is pulled off the occluded region: shifted and shrunk.
  RenderTargets targets = MakeRenderTargets(input.image, input.human_mask, input.object_mask, size, cfg.render_loss);

  // --- Gaussians ---
  InitialGaussians init = InitGaussians(input.human, input.object, targets.image, cam, cfg.init, cfg.seed);
  const int nh = init.num_human;
  const int no = init.NumObject();
  const int n = nh + no;
  Points& means = init.means;
  Covariances& cov = init.covariances;
  Eigen::VectorXd& logits = init.opacity_logits;
  Colors3& colors = init.colors;
  const Eigen::Vector3d eye = CameraCentre(cam);
  const Points obj_means0 = means.bottomRows(no);
  const Covariances obj_cov0 = cov.bottomRows(no);
  std::vector<std::uint8_t> inc_h(n, 0), inc_o(n, 0);
  for (int i = 0; i < n; ++i) (i < nh ? inc_h : inc_o)[i] = 1;

  // Object size (for normalising the HOI terms) and mesh queries.
  const double size_m = HoiLengthScale(input.object);
  geometry::MeshQuery human_query(input.human.vertices, input.human.faces);  // rebuilt when the body moves
  // Optional SMPL-X body-pose corrections: the human Gaussians' means follow the corrected body.
  std::optional<BodyPoseCorrection> body_pose;
  const BodyPoseCorrectionOptions body_pose_options = BodyPoseOptionsFrom(cfg);
  if (input.smplx_model) {
    const mesh::TriangleMesh posed = PosedHumanMesh(*input.smplx_model, input.smplx_params, input.world_from_body);
    HOI_CHECK(posed.NumVertices() == nh && (posed.vertices - input.human.vertices).cwiseAbs().maxCoeff() < 1e-6,
              "OptimizeHoi: the human mesh ({} vertices) is not the SMPL-X model ({} vertices) posed by the given "
              "parameters",
              nh, posed.NumVertices());
    if (body_pose_options.enabled)
      body_pose.emplace(*input.smplx_model, input.smplx_params, input.world_from_body, body_pose_options);
  }
  geometry::Points human_v = input.human.vertices;  // current human vertices (working frame)
  const Covariances human_cov0 = cov.topRows(nh);
  const geometry::MeshQuery object_query(input.object.vertices, input.object.faces);  // initial pose

  // The translation is learned in a camera-aligned basis (image x, image y, viewing ray through
  // the initial object centre): t = B·τ, with its own learning rate along the ray.
  const ObjectPoseParameterisation pose(input.object.VertexCentroid(), cam);
  const Eigen::Vector3d ray = pose.Ray();

  // --- parameters: ω(3) τ(3) log_s(1) logits(n) colours(3n) ---
  const int np = 7 + n + 3 * n;
  Eigen::VectorXd params = Eigen::VectorXd::Zero(np);
  params.segment(7, n) = logits;
  for (int i = 0; i < n; ++i) params.segment(7 + n + 3 * i, 3) = colors.row(i).transpose();
  Adam adam(LearningRates(cfg, n));
  TranslationStep tau_step;
  if (cfg.learn.translation)
    tau_step.lr = Eigen::Vector3d(cfg.learning_rates.translation, cfg.learning_rates.translation,
                                  cfg.learning_rates.translation_ray);
  tau_step.separate_ray = use_region && cfg.hoi_loss.contact.annotated.separate_ray_step;

  GaussianRasterizer rast[3] = {GaussianRasterizer(pool), GaussianRasterizer(pool), GaussianRasterizer(pool)};
  const std::vector<std::uint8_t>* include[3] = {nullptr, &inc_h, &inc_o};

  auto apply_pose = [&](const Eigen::VectorXd& p) {
    pose.Apply(pose.Unpack(p), obj_means0, obj_cov0, nh, &means, &cov);
    logits = p.segment(7, n);
    for (int i = 0; i < n; ++i) colors.row(i) = p.segment(7 + n + 3 * i, 3).transpose();
  };
  auto render_all = [&](const camera::PinholeCamera& c) {
    GaussianRasterizer r(pool);
    return ToRgb8(r.Forward(c, {&means, &cov, &logits, &colors}).color);
  };
  const Eigen::Vector3d scene_centre = 0.5 * (pose.Centre() + input.human.VertexCentroid());
  const camera::PinholeCamera side_cam = OrbitCamera(cam, scene_centre, M_PI / 2);

  OptimizerResult result;
  OptimizerSummary& summary = result.summary;
  summary.num_human_gaussians = nh;
  summary.num_object_gaussians = no;
  summary.contact_source = contact_source;
  summary.body_pose_corrected = body_pose.has_value();
  result.working_camera = cam;
  apply_pose(params);
  result.render_initial = render_all(cam);
  result.render_side_initial = render_all(side_cam);

  // Spill calibration (render_loss.calibrate_spill): the Gaussians' alpha reaches beyond the
  // mesh silhouette (each Gaussian is ~1 px wide, the composite saturates inside), so a render
  // of the CORRECT pose does not equal its mask, and every silhouette term shrinks the object
  // (by 2 px on its outline: −10 to −20 % in scale for the 10–30 px wide objects of a 256 px
  // image). The targets get the start render's own discrepancy from the start pose's hard
  // silhouette (CalibrateSpill), so at the start pose the render terms are balanced, and the
  // pose moves only for the mask's and image's differences from that pose.
  if (cfg.render_loss.calibrate_spill) {
    const camera::MultiRasterBuffers sil = camera::RasterizeMany(input.camera, {&input.human, &input.object});
    cv::Mat s8[3] = {cv::Mat(sil.mesh_id >= 0), cv::Mat(sil.mesh_id == 0), cv::Mat(sil.mesh_id == 1)};
    for (int k = 0; k < 3; ++k) {
      const RenderImages r0 = rast[k].Forward(cam, {&means, &cov, &logits, &colors, include[k]});
      CalibrateSpill(r0, WorkingMask(s8[k], size, cfg.render_loss.soft_masks), targets.visible[k], &targets.mask[k],
                     &targets.color[k]);
    }
  }

  const int total = cfg.iterations.stage1 + cfg.iterations.stage2;
  ContactScore contact;
  contact.score = Eigen::VectorXd::Zero(nh);
  auto update_contact = [&]() { contact = ScoreContact(human_v, logits, means.bottomRows(no), cfg.contact, size_m); };
  // The annotated contact region (sources annotated and both): the vertices of each annotated
  // part; parts without vertices in this mesh are dropped.
  std::vector<std::vector<int>> region_parts;
  if (use_region) {
    region_parts = PartRegion(*input.part_map, input.annotated_contact_parts);
    HOI_CHECK(!region_parts.empty(), "OptimizeHoi: no vertex of the human mesh lies in an annotated contact part");
  }
  int region_vertices = 0;
  for (const auto& p : region_parts) region_vertices += static_cast<int>(p.size());

  // Depth-aware contact initialisation: with annotated parts (whatever the source of the
  // contact term), the object first moves along the viewing ray until those parts touch it,
  // when the evidence gate finds them apart and the move closing that gap (DepthMoveWarranted).
  if (cfg.hoi_loss.contact.enabled && cfg.hoi_loss.contact.depth_init.enabled &&
      !input.annotated_contact_parts.empty() && input.part_map) {
    const std::vector<std::vector<int>> parts = PartRegion(*input.part_map, input.annotated_contact_parts);
    if (!parts.empty()) {
      const auto& di = cfg.hoi_loss.contact.depth_init;
      if (cfg.learn.translation) {
        result.depth_init_move =
            ContactDepthOffset(human_v, parts, obj_means0, ray, di.range_m, di.step_m, di.tolerance_m);
        result.depth_init_searched = true;
        if (DepthMoveWarranted(result.depth_init_move, di.min_gap_m, di.min_closing)) {
          params(5) += result.depth_init_move.dz_m;  // τ's ray entry
          result.depth_init_m = result.depth_init_move.dz_m;
          result.depth_init_applied = true;
        }
      }
    }
  }
  summary.setup_seconds = SecondsSince(t_start);

  auto t_stage = std::chrono::steady_clock::now();
  for (int it = 0; it < total; ++it) {
    if (cancel.Cancelled()) {
      result.cancelled = true;
      break;
    }
    const int stage = it < cfg.iterations.stage1 ? 1 : 2;
    if (it == cfg.iterations.stage1 && it > 0) {
      summary.stages[0].seconds = SecondsSince(t_stage);
      t_stage = std::chrono::steady_clock::now();
    }
    apply_pose(params);
    if (body_pose) {
      human_v = body_pose->Vertices();
      means.topRows(nh) = human_v;
      body_pose->UpdateCovariances(human_cov0, &cov, 0);
      if (stage == 2 && ((cfg.hoi_loss.collision.enabled && cfg.hoi_loss.collision.weight > 0) ||
                         (use_region && cfg.hoi_loss.contact.annotated.barrier > 0)))
        human_query = geometry::MeshQuery(human_v, input.human.faces);
    }
    IterationLosses rec;
    rec.iteration = it;
    rec.stage = stage;
    LossTerms terms;
    RenderImages out[3];
    for (int k = 0; k < 3; ++k) out[k] = rast[k].Forward(cam, {&means, &cov, &logits, &colors, include[k]});
    RenderTermGradients rg_out;
    RenderTerms(cfg.render_loss, out, targets, &terms, &rg_out);
    HoiTermGradients hoi;
    hoi.object_points = Points::Zero(no, 3);
    if (stage == 2) {
      const ObjectPoseParameterisation::Pose now = pose.Unpack(params);
      const Points op = means.bottomRows(no);
      std::vector<std::vector<int>> facing;
      const std::vector<std::vector<int>>* parts = &region_parts;
      if (use_region && contact_source == "both" && cfg.hoi_loss.contact.annotated.weight > 0) {
        // Each part keeps the facing_fraction of its vertices with the lowest predicted score
        // (those facing the object: near it, or hidden by it).
        update_contact();
        facing = FacingRegion(region_parts, contact.score, cfg.hoi_loss.contact.annotated.facing_fraction);
        parts = &facing;
        region_vertices = 0;
        for (const auto& p : facing) region_vertices += static_cast<int>(p.size());
      } else if (!use_region && cfg.hoi_loss.contact.enabled && cfg.hoi_loss.contact.weight > 0) {
        update_contact();
      }
      HoiTermsInput hin;
      hin.stage2_iteration = it - cfg.iterations.stage1;
      hin.human_render = &out[1];
      hin.object_render = &out[2];
      hin.human_mask = &targets.human_mask;
      hin.object_mask = &targets.object_mask;
      hin.object_points = &op;
      hin.human_vertices = &human_v;
      hin.human_query = &human_query;
      hin.object = &input.object;
      hin.object_query = &object_query;
      hin.pose = now;
      hin.centre = pose.Centre();
      hin.length_scale = size_m;
      hin.use_region = use_region;
      hin.region_parts = parts;
      hin.predicted_vertices = &contact.vertices;
      hin.human_gradients = body_pose.has_value();
      HoiTerms(cfg.hoi_loss, hin, &terms, &rg_out.alpha[1], &hoi);
    }
    if (body_pose && body_pose_options.prior_weight > 0) terms.Add("pose_prior", body_pose->PriorLoss());
    rec.terms = std::move(terms.terms);
    rec.terms["total"] = terms.total;
    result.losses.push_back(rec);

    // --- backward ---
    Points g_means;
    Eigen::VectorXd grad =
        ParameterGradient(rast, rg_out, hoi, pose, params, means, cov, nh, cfg.render_loss.along_ray, &g_means);
    // Pose warm-up: the first iterations fit only the Gaussians' opacities and colours to the
    // input pose (the initial opacity 0.1 renders a soft, wrong-sized silhouette).
    if (it < cfg.iterations.pose_warmup) grad.head<7>().setZero();
    adam.Step(params, grad);
    if (it >= cfg.iterations.pose_warmup) tau_step.Step(grad.segment<3>(3), params.segment<3>(3));
    // Body-pose corrections: the human means' rendering gradient drives joint rotations in the
    // image plane only (BodyPoseCorrection::ImagePlaneGradient); with learn.body_pose_from_hoi
    // collision and contact drive all three axes too (off by default: early in stage 2 they
    // mostly reflect the object's error, and bent the synthetic bodies by 10-25 mm MPVPE).
    if (body_pose) {
      body::PoseGradientMatrix g_body = body_pose->ImagePlaneGradient(g_means.topRows(nh), eye);
      if (body_pose_options.from_hoi && hoi.human_points.rows() == nh && !hoi.human_points.isZero(0.0))
        g_body += body_pose->DataGradient(hoi.human_points);
      body_pose->Step(g_body);
    }
    ClampParameters(cfg.limits.scale_ratio, n, &params);
    if (progress)
      progress(static_cast<std::size_t>(it + 1), static_cast<std::size_t>(total), stage == 1 ? "stage 1" : "stage 2");
  }
  const int done = static_cast<int>(result.losses.size());
  summary.stages[done > cfg.iterations.stage1 ? 1 : 0].seconds = SecondsSince(t_stage);

  apply_pose(params);
  if (body_pose) {
    human_v = body_pose->Vertices();
    means.topRows(nh) = human_v;
    body_pose->UpdateCovariances(human_cov0, &cov, 0);
    result.body_params = body_pose->CorrectedParams();
    result.body_pose_correction = body_pose->Correction();
  }
  result.human_vertices = human_v;
  result.delta = pose.Delta(pose.Unpack(params));
  update_contact();
  result.contact_score = contact.score;
  result.contact_source = contact_source;
  result.contact_region_vertices = use_region ? region_vertices : static_cast<int>(contact.vertices.size());
  result.contact_vertices = contact.vertices;
  if (input.part_map)
    result.contact_parts = ContactParts(*input.part_map, contact.vertices, cfg.contact.min_part_vertices);
  result.render_final = render_all(cam);
  result.render_side_final = render_all(side_cam);
  result.seconds = SecondsSince(t_start);
  FillSummary(cfg, result, &summary);
  return result;
}

}  // namespace hoi::splat
