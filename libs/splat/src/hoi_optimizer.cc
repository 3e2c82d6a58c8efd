#include "hoi/splat/hoi_optimizer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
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
#include "hoi/splat/rasterizer.h"

namespace hoi::splat {

using nlohmann::json;

json DefaultOptimizerConfig() {
  json j = OptimizerOptions{}.ToJson();
  j["threads"] = ExecutionOptions{}.threads;
  return j;
}

double ContactDepthOffset(const geometry::Points& human, const std::vector<std::vector<int>>& parts,
                          const geometry::Points& object_points, const Eigen::Vector3d& ray, double range_m,
                          double step_m, double tolerance_m) {
  HOI_CHECK(step_m > 0 && range_m >= 0 && tolerance_m >= 0, "ContactDepthOffset: bad grid (range {}, step {})",
            range_m, step_m);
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
    if (n == 0) return 0.0;
    offsets.push_back(dz);
    energy.push_back(e / n);
  }
  // The least move within tolerance of the best: contact on the side of the body where the
  // object already is; 0 when the parts already touch as well as they can.
  const double e_min = *std::min_element(energy.begin(), energy.end());
  double chosen = 0, chosen_abs = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < offsets.size(); ++i)
    if (energy[i] <= e_min + tolerance_m && std::fabs(offsets[i]) < chosen_abs) {
      chosen = offsets[i];
      chosen_abs = std::fabs(offsets[i]);
    }
  return chosen;
}

std::vector<std::string> OptimizerPresetNames() {
  return {"gs-only", "gs+depth", "gs+colli", "gs+depth+colli", "full", "silhouette"};
}

json OptimizerPreset(const std::string& name) {
  auto hoi = [](bool depth, bool colli, bool contact) {
    return json{{"hoi_loss",
                 {{"depth", {{"enabled", depth}}},
                  {"collision", {{"enabled", colli}}},
                  {"contact", {{"enabled", contact}}}}}};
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
      HOI_CHECK(num_ok || b.type() == it->type(), "{}: '{}' must be of type {} (got {})", what, it.key(),
                b.type_name(), it->type_name());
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

namespace {

cv::Mat ToFloatRgb(const cv::Mat& rgb8, const cv::Size& size) {
  cv::Mat resized, f;
  if (rgb8.size() == size) resized = rgb8;
  else cv::resize(rgb8, resized, size, 0, 0, cv::INTER_AREA);
  resized.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return f;
}

// The mask at the working size: foreground = value > 127 at full resolution; `soft`: each
// working pixel gets the fraction of its area that is foreground (else that fraction > 0.5).
cv::Mat ToFloatMask(const cv::Mat& mask8, const cv::Size& size, bool soft) {
  cv::Mat bin = mask8 > 127, resized, f;
  if (bin.size() == size) resized = bin;
  else cv::resize(bin, resized, size, 0, 0, cv::INTER_AREA);
  if (!soft) resized = resized > 127;
  resized.convertTo(f, CV_32FC1, 1.0 / 255.0);
  return f;
}

cv::Mat ToRgb8(const cv::Mat& color) {
  cv::Mat out;
  color.convertTo(out, CV_8UC3, 255.0);
  return out;
}

// Mean distance to the k nearest other points.
Eigen::VectorXd MeanKnnDistance(const geometry::Points& pts, int k) {
  const geometry::KdTree tree(pts);
  Eigen::VectorXd d(pts.rows());
  std::vector<int> idx;
  std::vector<double> sq;
  for (Eigen::Index i = 0; i < pts.rows(); ++i) {
    tree.KNearest(pts.row(i).transpose(), k + 1, &idx, &sq);
    double s = 0;
    int n = 0;
    for (std::size_t j = 0; j < idx.size(); ++j) {
      if (idx[j] == i) continue;
      if (n == k) break;
      s += std::sqrt(sq[j]);
      ++n;
    }
    d(i) = n ? s / n : 0.0;
  }
  return d;
}

Eigen::Vector3f SampleImage(const cv::Mat& rgbf, const camera::PinholeCamera& cam, const Eigen::Vector3d& x) {
  const Eigen::Vector3d c = cam.cam_from_world_rotation * x + cam.cam_from_world_translation;
  if (c.z() <= 0) return Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  const int u = std::clamp(static_cast<int>(std::lround(cam.fx * c.x() / c.z() + cam.cx)), 0, rgbf.cols - 1);
  const int v = std::clamp(static_cast<int>(std::lround(cam.fy * c.y() / c.z() + cam.cy)), 0, rgbf.rows - 1);
  const cv::Vec3f p = rgbf.at<cv::Vec3f>(v, u);
  return Eigen::Vector3f(p[0], p[1], p[2]);
}

// The camera orbited by `angle` radians about the vertical (camera y) axis through `centre`.
camera::PinholeCamera OrbitCamera(const camera::PinholeCamera& cam, const Eigen::Vector3d& centre_world,
                                  double angle) {
  camera::PinholeCamera out = cam;
  const Eigen::Matrix3d r = cam.cam_from_world_rotation;
  const Eigen::Vector3d c_cam = r * centre_world + cam.cam_from_world_translation;
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // New camera frame: x' = Ryᵀ·(x_cam − c_cam) + c_cam; compose with world → camera.
  out.cam_from_world_rotation = ry.transpose() * r;
  out.cam_from_world_translation = ry.transpose() * (cam.cam_from_world_translation - c_cam) + c_cam;
  return out;
}

}  // namespace

OptimizerResult OptimizeHoi(const OptimizerInput& input, const json& config, const ProgressCallback& progress,
                            const CancelToken& cancel) {
  return OptimizeHoi(input, OptimizerOptions::FromJson(config), ExecutionFromJson(config), progress, cancel);
}

OptimizerResult OptimizeHoi(const OptimizerInput& input, const OptimizerOptions& cfg,
                            const ExecutionOptions& execution, const ProgressCallback& progress,
                            const CancelToken& cancel) {
  const auto t_start = std::chrono::steady_clock::now();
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
  const std::string contact_source =
      ResolveContactSource(cfg.hoi_loss.contact.source, !input.annotated_contact_parts.empty(), "OptimizeHoi");
  const bool use_region = cfg.hoi_loss.contact.enabled && contact_source != "predicted";

  std::optional<ThreadPool> owned_pool;
  ThreadPool* const pool = execution.pool ? execution.pool : PoolForThreads(execution.threads, owned_pool);
  const camera::PinholeCamera cam = input.camera.Rescaled(cfg.image_long_side);
  const cv::Size size(cam.width, cam.height);
  const cv::Mat img = ToFloatRgb(input.image, size);
  // Soft masks (render_loss.soft_masks): a boundary pixel's target is its foreground fraction,
  // not 0 or 1. Binarised targets bias every silhouette term at the working resolution: the
  // Gaussians' alpha falls off over about a pixel at the rim, so a hard edge pulls small
  // objects inward (tens of per cent of scale for an object 10–15 px wide) and pushes an
  // occluded object into the hidden region, where nothing holds it back.
  const cv::Mat mask_h = ToFloatMask(input.human_mask, size, cfg.render_loss.soft_masks),
                mask_o = ToFloatMask(input.object_mask, size, cfg.render_loss.soft_masks);
  cv::Mat mask_all = cv::max(mask_h, mask_o);
  HOI_CHECK(cv::countNonZero(mask_o) > 0, "OptimizeHoi: the object mask is empty at {}x{}", cam.width, cam.height);
  // Occlusion: the masks are the VISIBLE parts (the human hides part of the object and vice
  // versa), so a single-body render is compared to its mask only where the OTHER body's mask
  // (dilated by dilate_px for the resampled mask borders) does not cover the pixel; there the
  // body may or may not continue behind the occluder, which one view cannot tell. Implemented
  // as the render and the target both multiplied by the visibility weight w (0 on the other
  // body's mask), so every render term (L1, mask L2, D-SSIM, centroid, area) sees w·render.
  // Without it the object render is pulled off the occluded region: shifted and shrunk.
  auto visibility = [&](const cv::Mat& other) {
    cv::Mat m = other.clone();
    if (cfg.render_loss.occlusion.dilate_px > 0) {
      const int k = 2 * cfg.render_loss.occlusion.dilate_px + 1;
      cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    }
    return cv::Mat(1.0 - m);
  };
  cv::Mat visible[3];  // empty: every pixel counts
  if (cfg.render_loss.occlusion.human) visible[1] = visibility(mask_o);
  if (cfg.render_loss.occlusion.object) visible[2] = visibility(mask_h);
  cv::Mat target[3], loss_mask[3];
  const cv::Mat* target_mask[3] = {&mask_all, &mask_h, &mask_o};
  for (int k = 0; k < 3; ++k) {
    // Own buffers: the spill calibration below writes into loss_mask, never into the masks.
    loss_mask[k] = visible[k].empty() ? target_mask[k]->clone() : cv::Mat(target_mask[k]->mul(visible[k]));
    cv::Mat m3;
    cv::cvtColor(loss_mask[k], m3, cv::COLOR_GRAY2RGB);
    target[k] = img.mul(m3);
  }

  // --- Gaussians ---
  const int nh = input.human.NumVertices();
  geometry::Points obj_pts;
  Colors3 obj_col;
  if (cfg.init.object_source == "samples") {
    const mesh::SurfaceSamples s = mesh::SampleSurface(input.object, cfg.init.object_gaussians, cfg.seed);
    obj_pts = s.points;
    obj_col.resize(obj_pts.rows(), 3);
    for (Eigen::Index i = 0; i < obj_pts.rows(); ++i) {
      if (input.object.HasColors()) {
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k)
          c += s.barycentric(i, k) * input.object.colors.row(input.object.faces(s.faces(i), k)).cast<double>().transpose();
        obj_col.row(i) = c.transpose();
      } else {
        obj_col.row(i) = SampleImage(img, cam, obj_pts.row(i).transpose()).cast<double>().transpose();
      }
    }
  } else {
    const mesh::TriangleMesh dec = input.object.NumVertices() > cfg.init.object_gaussians
                                       ? mesh::Decimate(input.object, cfg.init.object_gaussians)
                                       : input.object;
    obj_pts = dec.vertices;
    obj_col.resize(obj_pts.rows(), 3);
    for (Eigen::Index i = 0; i < obj_pts.rows(); ++i) {
      if (dec.HasColors()) obj_col.row(i) = dec.colors.row(i).cast<double>();
      else obj_col.row(i) = SampleImage(img, cam, obj_pts.row(i).transpose()).cast<double>().transpose();
    }
  }
  const int no = static_cast<int>(obj_pts.rows());
  const int n = nh + no;
  Points means(n, 3);
  Covariances cov(n, 6);
  Eigen::VectorXd logits(n);
  Colors3 colors(n, 3);
  means.topRows(nh) = input.human.vertices;
  means.bottomRows(no) = obj_pts;
  const Eigen::Vector3d eye = -cam.cam_from_world_rotation.transpose() * cam.cam_from_world_translation;
  const std::vector<bool> back = body::BackFacingVertices(input.human, eye);
  const Eigen::VectorXd dh = MeanKnnDistance(input.human.vertices, cfg.init.knn);
  const Eigen::VectorXd dob = MeanKnnDistance(obj_pts, cfg.init.knn);
  for (int i = 0; i < n; ++i) {
    const double d = i < nh ? dh(i) : dob(i - nh);
    double s2 = (i < nh ? cfg.init.human_sigma2_factor : cfg.init.object_sigma2_factor) * d * d;
    s2 = std::max(s2, 1e-10);
    cov.row(i) << s2, 0, 0, s2, 0, s2;
    logits(i) = Logit(i < nh && back[i] ? cfg.init.backface_opacity : cfg.init.opacity);
    if (i < nh) colors.row(i) = SampleImage(img, cam, means.row(i).transpose()).cast<double>().transpose();
  }
  colors.bottomRows(no) = obj_col;
  const Points obj_means0 = obj_pts;
  const Covariances obj_cov0 = cov.bottomRows(no);
  const Eigen::Vector3d centre = input.object.VertexCentroid();
  std::vector<std::uint8_t> inc_h(n, 0), inc_o(n, 0);
  for (int i = 0; i < n; ++i) (i < nh ? inc_h : inc_o)[i] = 1;

  // Object size (for normalising the HOI terms) and mesh queries.
  const double volume = std::abs(mesh::SignedVolume(input.object));
  const Eigen::Vector3d ext = input.object.vertices.colwise().maxCoeff() - input.object.vertices.colwise().minCoeff();
  const double size_m = volume > 0 ? std::cbrt(volume) : ext.maxCoeff();
  geometry::MeshQuery human_query(input.human.vertices, input.human.faces);  // rebuilt when the body moves
  // Optional SMPL-X body-pose corrections: the human Gaussians' means follow the corrected body.
  std::optional<BodyPoseCorrection> body_pose;
  const BodyPoseCorrectionOptions body_pose_options = BodyPoseOptionsFrom(cfg);
  if (input.smplx_model) {
    const mesh::TriangleMesh posed = PosedHumanMesh(*input.smplx_model, input.smplx_params, input.world_from_body);
    HOI_CHECK(posed.NumVertices() == nh && (posed.vertices - input.human.vertices).cwiseAbs().maxCoeff() < 1e-6,
              "OptimizeHoi: the human mesh ({} vertices) is not the SMPL-X model ({} vertices) posed by the given "
              "parameters", nh, posed.NumVertices());
    if (body_pose_options.enabled) body_pose.emplace(*input.smplx_model, input.smplx_params, input.world_from_body, body_pose_options);
  }
  geometry::Points human_v = input.human.vertices;  // current human vertices (working frame)
  const Covariances human_cov0 = cov.topRows(nh);
  const geometry::MeshQuery object_query(input.object.vertices, input.object.faces);  // initial pose

  // The translation is learned in a camera-aligned basis (columns: image x, image y, viewing
  // ray through the initial object centre, all in the working frame): t = ray_basis·τ, with
  // its own learning rate along the ray (learning_rates.translation_ray).
  Eigen::Matrix3d ray_basis;
  {
    const Eigen::Vector3d ray0 = (centre - eye).normalized();
    Eigen::Vector3d ex = cam.cam_from_world_rotation.row(0).transpose();
    ex = (ex - ray0 * ray0.dot(ex)).normalized();
    ray_basis.col(0) = ex;
    ray_basis.col(1) = ray0.cross(ex);
    ray_basis.col(2) = ray0;
  }
  const Eigen::Vector3d ray = ray_basis.col(2);

  // --- parameters: ω(3) τ(3) log_s(1) logits(n) colours(3n) ---
  const int np = 7 + n + 3 * n;
  Eigen::VectorXd params = Eigen::VectorXd::Zero(np);
  params.segment(7, n) = logits;
  for (int i = 0; i < n; ++i) params.segment(7 + n + 3 * i, 3) = colors.row(i).transpose();
  Eigen::VectorXd lr(np);
  lr.segment(0, 3).setConstant(cfg.learn.rotation ? cfg.learning_rates.rotation : 0.0);
  // The translation has its own Adam with ONE second moment for the whole vector (see the
  // update below); the per-entry Adam leaves it alone.
  lr.segment(3, 3).setZero();
  const Eigen::Vector3d lr_tau = cfg.learn.translation ? Eigen::Vector3d(cfg.learning_rates.translation, cfg.learning_rates.translation, cfg.learning_rates.translation_ray)
                                                 : Eigen::Vector3d::Zero();
  Eigen::Vector3d tau_m = Eigen::Vector3d::Zero();
  double tau_v = 0, tau_v_ray = 0;
  int tau_steps = 0;
  const bool separate_ray_step = use_region && cfg.hoi_loss.contact.annotated.separate_ray_step;
  lr(6) = cfg.learn.scale ? cfg.learning_rates.scale : 0.0;
  lr.segment(7, n).setConstant(cfg.learn.opacity ? cfg.learning_rates.opacity : 0.0);
  lr.segment(7 + n, 3 * n).setConstant(cfg.learn.color ? cfg.learning_rates.color : 0.0);
  Adam adam(lr);

  GaussianRasterizer rast[3] = {GaussianRasterizer(pool), GaussianRasterizer(pool), GaussianRasterizer(pool)};
  const std::vector<std::uint8_t>* include[3] = {nullptr, &inc_h, &inc_o};
  const char* names[3] = {"all", "human", "object"};

  auto unpack = [&](const Eigen::VectorXd& p, Eigen::Matrix3d* r, double* s, Eigen::Vector3d* t) {
    *r = geometry::RotationFromAxisAngle(p.segment<3>(0));
    *t = ray_basis * p.segment<3>(3);
    *s = std::exp(p(6));
  };
  auto apply_pose = [&](const Eigen::VectorXd& p) {
    Eigen::Matrix3d r;
    double s;
    Eigen::Vector3d t;
    unpack(p, &r, &s, &t);
    for (int i = 0; i < no; ++i) {
      const Eigen::Vector3d x0 = obj_means0.row(i).transpose();
      means.row(nh + i) = (s * r * (x0 - centre) + centre + t).transpose();
      SetCovariance(cov, nh + i, s * s * r * CovarianceMatrix(obj_cov0, i) * r.transpose());
    }
    logits = p.segment(7, n);
    for (int i = 0; i < n; ++i) colors.row(i) = p.segment(7 + n + 3 * i, 3).transpose();
  };
  auto render_all = [&](const camera::PinholeCamera& c) {
    GaussianRasterizer r(pool);
    return ToRgb8(r.Forward(c, {&means, &cov, &logits, &colors}).color);
  };
  const Eigen::Vector3d scene_centre = 0.5 * (centre + input.human.VertexCentroid());
  const camera::PinholeCamera side_cam = OrbitCamera(cam, scene_centre, M_PI / 2);

  OptimizerResult result;
  result.working_camera = cam;
  apply_pose(params);
  result.render_initial = render_all(cam);
  result.render_side_initial = render_all(side_cam);

  // Spill calibration (render_loss.calibrate_spill): the Gaussians' alpha reaches beyond the
  // mesh silhouette (each Gaussian is ~1 px wide, the composite saturates inside), so a render
  // of the CORRECT pose does not equal its mask, and every silhouette term shrinks the object
  // (by 2 px on its outline: −10 to −20 % in scale for the 10–30 px wide objects of a 256 px
  // image). The targets get the start render's own discrepancy from the start pose's hard
  // silhouette S₀ (rasterized mesh, same soft resampling as the masks):
  //   mask  M′ = clamp(M + w·(A₀ − S₀), 0, 1),  colour  T′ = T + w·C₀·(1 − S₀),
  // so at the start pose the render terms are balanced, and the pose moves only for the
  // mask's and image's differences from that pose.
  if (cfg.render_loss.calibrate_spill) {
    const camera::MultiRasterBuffers sil = camera::RasterizeMany(input.camera, {&input.human, &input.object});
    cv::Mat s8[3] = {cv::Mat(sil.mesh_id >= 0), cv::Mat(sil.mesh_id == 0), cv::Mat(sil.mesh_id == 1)};
    for (int k = 0; k < 3; ++k) {
      const RenderImages r0 = rast[k].Forward(cam, {&means, &cov, &logits, &colors, include[k]});
      const cv::Mat s0 = ToFloatMask(s8[k], size, cfg.render_loss.soft_masks);
      cv::Mat da = r0.alpha - s0, outside = 1.0 - s0;
      if (!visible[k].empty()) {
        da = da.mul(visible[k]);
        outside = outside.mul(visible[k]);
      }
      loss_mask[k] = cv::min(cv::max(loss_mask[k] + da, 0.0), 1.0);
      cv::Mat o3;
      cv::cvtColor(outside, o3, cv::COLOR_GRAY2RGB);
      target[k] = target[k] + r0.color.mul(o3);
    }
  }

  const int total = cfg.iterations.stage1 + cfg.iterations.stage2;
  Eigen::VectorXd contact_score = Eigen::VectorXd::Zero(nh);
  std::vector<int> contact_vertices;
  auto update_contact = [&]() {
    // c = w_α·Norm(α) + w_d·Norm(d_nn) over human Gaussians; region c < τ.
    const geometry::Points op = means.bottomRows(no);
    const geometry::KdTree tree(op);
    Eigen::VectorXi idx;
    Eigen::VectorXd dist;
    tree.NearestAll(human_v, &idx, &dist);
    Eigen::VectorXd alpha(nh);
    for (int i = 0; i < nh; ++i) alpha(i) = Sigmoid(logits(i));
    auto norm01 = [](const Eigen::VectorXd& v) {
      const double lo = v.minCoeff(), hi = v.maxCoeff();
      return hi > lo ? Eigen::VectorXd((v.array() - lo) / (hi - lo)) : Eigen::VectorXd(Eigen::VectorXd::Zero(v.size()));
    };
    contact_score = cfg.contact.w_alpha * norm01(alpha) + cfg.contact.w_d * norm01(dist);
    contact_vertices.clear();
    // Optionally only vertices within max_distance_factor·Size of the object (0: no bound).
    const double max_d = cfg.contact.max_distance_factor > 0 ? cfg.contact.max_distance_factor * size_m
                                                     : std::numeric_limits<double>::infinity();
    for (int i = 0; i < nh; ++i)
      if (contact_score(i) < cfg.contact.tau && dist(i) <= max_d) contact_vertices.push_back(i);
  };
  // The annotated contact region (sources annotated and both): the vertices of each annotated
  // part; parts without vertices in this mesh are dropped.
  std::vector<std::vector<int>> region_parts;
  if (use_region) {
    const std::vector<std::vector<int>> by_part = input.part_map->VerticesOfParts();
    for (const int p : input.annotated_contact_parts)
      if (!by_part[p].empty()) region_parts.push_back(by_part[p]);
    HOI_CHECK(!region_parts.empty(), "OptimizeHoi: no vertex of the human mesh lies in an annotated contact part");
  }
  // With source both: each part keeps the facing_fraction of its vertices with the lowest
  // predicted score c (those facing the object: near it, or hidden by it).
  auto facing_region = [&]() {
    update_contact();
    std::vector<std::vector<int>> parts = region_parts;
    for (auto& part : parts) {
      const auto k = static_cast<std::ptrdiff_t>(
          std::max<long>(1, std::lround(cfg.hoi_loss.contact.annotated.facing_fraction * static_cast<double>(part.size()))));
      std::nth_element(part.begin(), part.begin() + (k - 1), part.end(), [&](int a, int b) {
        return contact_score(a) < contact_score(b) || (contact_score(a) == contact_score(b) && a < b);
      });
      part.resize(static_cast<std::size_t>(k));
    }
    return parts;
  };
  int region_vertices = 0;
  for (const auto& p : region_parts) region_vertices += static_cast<int>(p.size());

  // Depth-aware contact initialisation: with annotated parts (whatever the source of the
  // contact term), the object first moves along the viewing ray until those parts touch it.
  if (cfg.hoi_loss.contact.enabled && cfg.hoi_loss.contact.depth_init.enabled && !input.annotated_contact_parts.empty() && input.part_map) {
    const std::vector<std::vector<int>> by_part = input.part_map->VerticesOfParts();
    std::vector<std::vector<int>> parts;
    for (const int p : input.annotated_contact_parts)
      if (!by_part[p].empty()) parts.push_back(by_part[p]);
    if (!parts.empty()) {
      const double dz = ContactDepthOffset(human_v, parts, obj_means0, ray, cfg.hoi_loss.contact.depth_init.range_m, cfg.hoi_loss.contact.depth_init.step_m,
                                           cfg.hoi_loss.contact.depth_init.tolerance_m);
      if (cfg.learn.translation) {
        params(5) += dz;  // τ's ray entry
        result.depth_init_m = dz;
        result.depth_init_applied = true;
      }
    }
  }

  for (int it = 0; it < total; ++it) {
    if (cancel.Cancelled()) {
      result.cancelled = true;
      break;
    }
    const int stage = it < cfg.iterations.stage1 ? 1 : 2;
    apply_pose(params);
    if (body_pose) {
      human_v = body_pose->Vertices();
      means.topRows(nh) = human_v;
      body_pose->UpdateCovariances(human_cov0, &cov, 0);
      if (stage == 2 && ((cfg.hoi_loss.collision.enabled && cfg.hoi_loss.collision.weight > 0) || (use_region && cfg.hoi_loss.contact.annotated.barrier > 0)))
        human_query = geometry::MeshQuery(human_v, input.human.faces);
    }
    IterationLosses rec;
    rec.iteration = it;
    rec.stage = stage;
    double total_loss = 0;
    auto add = [&](const std::string& key, double v) {
      rec.terms[key] = v;
      total_loss += v;
    };
    RenderImages out[3];
    cv::Mat g_color[3], g_alpha[3], g_depth[3];
    cv::Mat pred_color[3], pred_alpha[3];  // the renders as the render terms see them (w·render)
    for (int k = 0; k < 3; ++k) {
      out[k] = rast[k].Forward(cam, {&means, &cov, &logits, &colors, include[k]});
      pred_color[k] = out[k].color;
      pred_alpha[k] = out[k].alpha;
      if (!visible[k].empty()) {
        cv::Mat w3;
        cv::cvtColor(visible[k], w3, cv::COLOR_GRAY2RGB);
        // New buffers (assigning the product to a Mat that shares out[k] would overwrite the render).
        pred_color[k] = cv::Mat(out[k].color.mul(w3));
        pred_alpha[k] = cv::Mat(out[k].alpha.mul(visible[k]));
      }
      g_color[k] = cv::Mat::zeros(size, CV_32FC3);
      g_alpha[k] = cv::Mat::zeros(size, CV_32FC1);
      cv::Mat g;
      if (cfg.render_loss.l1[k] > 0) {
        add(std::string("l1_") + names[k], cfg.render_loss.l1[k] * L1Loss(pred_color[k], target[k], &g));
        g_color[k] += cfg.render_loss.l1[k] * g;
      }
      if (cfg.render_loss.ssim[k] > 0) {
        add(std::string("ssim_") + names[k], cfg.render_loss.ssim[k] * DssimLoss(pred_color[k], target[k], &g));
        g_color[k] += cfg.render_loss.ssim[k] * g;
      }
      if (cfg.render_loss.mask[k] > 0) {
        add(std::string("mask_") + names[k], cfg.render_loss.mask[k] * MaskL2Loss(pred_alpha[k], loss_mask[k], &g));
        g_alpha[k] += cfg.render_loss.mask[k] * g;
      }
    }
    if (cfg.render_loss.centroid > 0) {
      cv::Mat g;
      add("centroid", cfg.render_loss.centroid * CentroidLoss(pred_alpha[2], loss_mask[2], &g));
      g_alpha[2] += cfg.render_loss.centroid * g;
    }
    if (cfg.render_loss.area > 0) {
      cv::Mat g;
      add("area", cfg.render_loss.area * AreaLoss(pred_alpha[2], loss_mask[2], &g));
      g_alpha[2] += cfg.render_loss.area * g;
    }
    // Chain through w·render: the gradients of the occluded pixels vanish.
    for (int k = 0; k < 3; ++k) {
      if (visible[k].empty()) continue;
      cv::Mat w3;
      cv::cvtColor(visible[k], w3, cv::COLOR_GRAY2RGB);
      g_color[k] = g_color[k].mul(w3);
      g_alpha[k] = g_alpha[k].mul(visible[k]);
    }
    cv::Mat hoi_alpha_object;  // the ordinal depth's dL/d(object alpha), kept apart (see along_ray)
    geometry::Points g_obj_points = geometry::Points::Zero(no, 3);  // extra dL/d(object means)
    geometry::Points g_human_points;  // extra dL/d(human vertices), with body-pose corrections only
    if (body_pose) g_human_points.setZero(nh, 3);
    // Contact pulls on the object's placement (rotation, translation) only: a one-way Chamfer
    // from a body region that surrounds the object is lowered by inflating the object, so its
    // gradient never reaches the scale, which the silhouette terms set.
    geometry::Points g_contact_points;
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> g_extra;  // (object point, dL/dpoint)
    // Object Gaussians inside the human (InsideDepthLoss), shared by collision and the barrier.
    double inside_loss = -1;
    geometry::Points inside_grad;
    std::vector<int> inside_idx;
    if (stage == 2) {
      if (cfg.hoi_loss.depth.enabled && cfg.hoi_loss.depth.weight > 0) {
        OrdinalDepthOptions o{cfg.hoi_loss.depth.coverage, cfg.hoi_loss.depth.clamp_m};
        cv::Mat gdh, gah, gdo, gao;
        const double l = OrdinalDepthLoss(out[1].depth, out[1].alpha, out[2].depth, out[2].alpha, mask_h, mask_o,
                                          o, &gdh, &gah, &gdo, &gao);
        add("depth", cfg.hoi_loss.depth.weight * l);
        g_depth[1] = cfg.hoi_loss.depth.weight * gdh;
        g_alpha[1] += cfg.hoi_loss.depth.weight * gah;
        g_depth[2] = cfg.hoi_loss.depth.weight * gdo;
        hoi_alpha_object = cfg.hoi_loss.depth.weight * gao;
      }
      if (cfg.hoi_loss.collision.enabled && cfg.hoi_loss.collision.weight > 0) {
        // Object Gaussians inside the human.
        const geometry::Points op = means.bottomRows(no);
        const double l1 = InsideDepthLoss(human_query, op, &inside_grad, nullptr, &inside_idx);
        inside_loss = l1;
        g_obj_points += (cfg.hoi_loss.collision.weight / size_m) * inside_grad;
        // Human vertices inside the object: tested in the initial object frame, where the
        // object mesh query lives; near the object's box only.
        Eigen::Matrix3d r;
        double s;
        Eigen::Vector3d t;
        unpack(params, &r, &s, &t);
        const Eigen::Vector3d lo = input.object.vertices.colwise().minCoeff().transpose();
        const Eigen::Vector3d hi = input.object.vertices.colwise().maxCoeff().transpose();
        std::vector<int> near;
        geometry::Points hin(nh, 3);
        for (int i = 0; i < nh; ++i) {
          const Eigen::Vector3d h = human_v.row(i).transpose();
          const Eigen::Vector3d m = r.transpose() * (h - centre - t) / s + centre;
          if ((m.array() >= lo.array()).all() && (m.array() <= hi.array()).all()) {
            hin.row(static_cast<Eigen::Index>(near.size())) = m.transpose();
            near.push_back(i);
          }
        }
        hin.conservativeResize(static_cast<Eigen::Index>(near.size()), 3);
        geometry::Points closest;
        std::vector<int> inside;
        double l2 = 0;
        if (!near.empty()) {
          InsideDepthLoss(object_query, hin, nullptr, &closest, &inside);
          for (const int j : inside) {
            const Eigen::Vector3d h = human_v.row(near[j]).transpose();
            const Eigen::Vector3d q = s * r * (closest.row(j).transpose() - centre) + centre + t;
            const double d = (h - q).norm();
            l2 += d;
            if (d > 1e-12) g_extra.push_back({q, -(cfg.hoi_loss.collision.weight / size_m) * (h - q) / (d * nh)});
            if (d > 1e-12 && body_pose) g_human_points.row(near[j]) += ((cfg.hoi_loss.collision.weight / size_m) * (h - q) / (d * nh)).transpose();
          }
          l2 /= nh;
        }
        add("collision", cfg.hoi_loss.collision.weight * (l1 + l2) / size_m);
      }
      if (use_region) {
        // The annotated region: each part's closest vertex is pulled onto the object surface
        // (PartContactLoss), at a weight ramped up over the first ramp_iters iterations of
        // stage 2; the barrier pushes object Gaussians inside the human out with barrier times
        // the pull's strength (the mean over the inside points, so it does not fade when few
        // are inside): a wrong region cannot drag the object through the body.
        const int it2 = it - cfg.iterations.stage1;
        const double ramp =
            cfg.hoi_loss.contact.annotated.ramp_iters > 0 ? std::min(1.0, (it2 + 1.0) / cfg.hoi_loss.contact.annotated.ramp_iters) : 1.0;
        const double w = cfg.hoi_loss.contact.annotated.weight * ramp;
        if (w > 0) {
          const std::vector<std::vector<int>> parts = contact_source == "both" ? facing_region() : region_parts;
          if (contact_source == "both") {
            region_vertices = 0;
            for (const auto& p : parts) region_vertices += static_cast<int>(p.size());
          }
          const geometry::Points op = means.bottomRows(no);
          const geometry::KdTree tree(op);
          geometry::Points g_to, g_from;
          const double l = PartContactLoss(human_v, parts, tree, op, cfg.hoi_loss.contact.annotated.delta_m, cfg.hoi_loss.contact.annotated.closest_fraction,
                                           body_pose ? &g_from : nullptr, &g_to);
          add("contact", w * l / size_m);
          g_contact_points = (w / size_m) * g_to;
          if (body_pose) g_human_points += (w / size_m) * g_from;
          if (cfg.hoi_loss.contact.annotated.barrier > 0) {
            if (inside_loss < 0) inside_loss = InsideDepthLoss(human_query, op, &inside_grad, nullptr, &inside_idx);
            if (!inside_idx.empty()) {
              const double f = static_cast<double>(no) / static_cast<double>(inside_idx.size());
              add("contact_barrier", w * cfg.hoi_loss.contact.annotated.barrier * f * inside_loss / size_m);
              g_obj_points += (w * cfg.hoi_loss.contact.annotated.barrier * f / size_m) * inside_grad;
            }
          }
        }
      } else if (cfg.hoi_loss.contact.enabled && cfg.hoi_loss.contact.weight > 0) {
        update_contact();
        if (!contact_vertices.empty()) {
          geometry::Points from(static_cast<Eigen::Index>(contact_vertices.size()), 3);
          for (std::size_t j = 0; j < contact_vertices.size(); ++j)
            from.row(static_cast<Eigen::Index>(j)) = human_v.row(contact_vertices[j]);
          const geometry::Points op = means.bottomRows(no);
          const geometry::KdTree tree(op);
          geometry::Points g_to, g_from;
          const double l = ChamferToLoss(from, tree, op, body_pose ? &g_from : nullptr, &g_to);
          add("contact", cfg.hoi_loss.contact.weight * l / (size_m * size_m));
          g_contact_points = (cfg.hoi_loss.contact.weight / (size_m * size_m)) * g_to;
          if (body_pose)
            for (std::size_t j = 0; j < contact_vertices.size(); ++j)
              g_human_points.row(contact_vertices[j]) += (cfg.hoi_loss.contact.weight / (size_m * size_m)) * g_from.row(static_cast<Eigen::Index>(j));
        }
      }
    }
    if (body_pose && body_pose_options.prior_weight > 0) add("pose_prior", body_pose->PriorLoss());
    rec.terms["total"] = total_loss;
    result.losses.push_back(rec);

    // --- backward ---
    Points g_means = Points::Zero(n, 3);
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
    for (int k = 0; k < 3; ++k) {
      const RasterGradients rg = rast[k].Backward(g_color[k], g_alpha[k], k == 2 ? cv::Mat() : g_depth[k]);
      accumulate(rg);
      if (k != 1) g_t_render += rg.means.bottomRows(no).colwise().sum().transpose();
    }
    if (!g_depth[2].empty() || !hoi_alpha_object.empty())
      accumulate(rast[2].Backward(cv::Mat(), hoi_alpha_object, g_depth[2]));  // ordinal depth
    g_means.bottomRows(no) += g_obj_points;
    // Chain the object's point/covariance gradients to (ω, t, log s).
    Eigen::Matrix3d r;
    double s;
    Eigen::Vector3d t;
    unpack(params, &r, &s, &t);
    Eigen::Vector3d g_t = Eigen::Vector3d::Zero(), g_delta = Eigen::Vector3d::Zero();
    double g_logs = 0;
    auto point_grad = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& g, bool to_scale = true) {
      const Eigen::Vector3d y = x - centre - t;
      g_t += g;
      if (to_scale) g_logs += g.dot(y);
      g_delta += y.cross(g);
    };
    for (int i = 0; i < no; ++i) {
      point_grad(means.row(nh + i).transpose(), g_means.row(nh + i).transpose());
      const Eigen::Matrix3d gs = CovarianceGradientMatrix(g_cov, nh + i);
      const Eigen::Matrix3d sg = CovarianceMatrix(cov, nh + i);
      g_logs += 2.0 * (gs.cwiseProduct(sg)).sum();
      const Eigen::Matrix3d m = sg * gs - gs * sg;
      g_delta += Eigen::Vector3d(m(1, 2) - m(2, 1), m(2, 0) - m(0, 2), m(0, 1) - m(1, 0));
    }
    for (const auto& [x, g] : g_extra) point_grad(x, g);
    if (g_contact_points.rows() == no)
      for (int i = 0; i < no; ++i)
        point_grad(means.row(nh + i).transpose(), g_contact_points.row(i).transpose(), false);
    // The render terms cannot tell depth from size at these distances (moving along the ray by
    // dz changes the projected size by dz/z only, which the scale explains at once); unless
    // render_loss.along_ray, their pull along the viewing ray is dropped: the depth comes from
    // the input (the coarse stage's depth map) and the 3D terms (ordinal depth, collision, contact).
    if (!cfg.render_loss.along_ray) g_t -= ray * ray.dot(g_t_render);
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(np);
    grad.segment<3>(0) = geometry::So3LeftJacobian(params.segment<3>(0)).transpose() * g_delta;
    grad.segment<3>(3) = ray_basis.transpose() * g_t;  // translation in (image x, image y, ray)
    grad(6) = g_logs;
    grad.segment(7, n) = g_logits;
    for (int i = 0; i < n; ++i) grad.segment(7 + n + 3 * i, 3) = g_colors.row(i).transpose();
    // Pose warm-up: the first iterations fit only the Gaussians' opacities and colours to the
    // input pose (the initial opacity 0.1 renders a soft, wrong-sized silhouette).
    if (it < cfg.iterations.pose_warmup) grad.head<7>().setZero();
    adam.Step(params, grad);
    // Translation: Adam with a shared second moment (the mean square over the 3 entries), so the
    // step follows the gradient's DIRECTION. A per-entry Adam walks a direction with tiny but
    // steady gradients (along the ray, where only the weak 3D terms act) at the full rate.
    if (it >= cfg.iterations.pose_warmup) {
      constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-8;
      const Eigen::Vector3d g = grad.segment<3>(3);
      ++tau_steps;
      tau_m = b1 * tau_m + (1 - b1) * g;
      const Eigen::Vector3d m_hat = tau_m / (1 - std::pow(b1, tau_steps));
      if (separate_ray_step) {
        // A trusted contact region (annotated, both; hoi_loss.contact.annotated.separate_ray_step):
        // the ray entry gets its own second moment, so the contact's pull along the ray moves
        // the depth at up to learning_rates.translation_ray per iteration however strong the
        // image-plane gradients are; the image-plane entries share theirs.
        tau_v = b2 * tau_v + (1 - b2) * g.head<2>().squaredNorm() / 2.0;
        tau_v_ray = b2 * tau_v_ray + (1 - b2) * g(2) * g(2);
        const double bias2 = 1 - std::pow(b2, tau_steps);
        params.segment<2>(3) -= lr_tau.head<2>().cwiseProduct(m_hat.head<2>()) / (std::sqrt(tau_v / bias2) + eps);
        params(5) -= lr_tau(2) * m_hat(2) / (std::sqrt(tau_v_ray / bias2) + eps);
      } else {
        tau_v = b2 * tau_v + (1 - b2) * g.squaredNorm() / 3.0;
        const double v_hat = tau_v / (1 - std::pow(b2, tau_steps));
        params.segment<3>(3) -= lr_tau.cwiseProduct(m_hat) / (std::sqrt(v_hat) + eps);
      }
    }
    // Body-pose corrections: the human means' rendering gradient drives joint rotations in the
    // image plane only (BodyPoseCorrection::ImagePlaneGradient); with learn.body_pose_from_hoi
    // collision and contact drive all three axes too (off by default: early in stage 2 they
    // mostly reflect the object's error, and bent the synthetic bodies by 10-25 mm MPVPE).
    if (body_pose) {
      body::PoseGradientMatrix g_pose = body_pose->ImagePlaneGradient(g_means.topRows(nh), eye);
      if (body_pose_options.from_hoi && g_human_points.rows() == nh && !g_human_points.isZero(0.0))
        g_pose += body_pose->DataGradient(g_human_points);
      body_pose->Step(g_pose);
    }
    // The scale stays within [1/scale_ratio, scale_ratio] of the input: one view cannot tell a
    // smaller object nearer the camera from a larger one farther away.
    const double max_log_s = std::log(cfg.limits.scale_ratio);
    params(6) = std::clamp(params(6), -max_log_s, max_log_s);
    // Keep opacities away from exact 0/1 and colours in range.
    for (int i = 0; i < n; ++i) {
      params(7 + i) = std::clamp(params(7 + i), -15.0, 15.0);
      for (int c = 0; c < 3; ++c) params(7 + n + 3 * i + c) = std::clamp(params(7 + n + 3 * i + c), 0.0, 1.0);
    }
    if (progress) progress(static_cast<std::size_t>(it + 1), static_cast<std::size_t>(total), stage == 1 ? "stage 1" : "stage 2");
  }

  apply_pose(params);
  if (body_pose) {
    human_v = body_pose->Vertices();
    means.topRows(nh) = human_v;
    body_pose->UpdateCovariances(human_cov0, &cov, 0);
    result.body_params = body_pose->CorrectedParams();
    result.body_pose_correction = body_pose->Correction();
  }
  result.human_vertices = human_v;
  Eigen::Matrix3d r;
  double s;
  Eigen::Vector3d t;
  unpack(params, &r, &s, &t);
  // x' = s·R·(x − c) + c + t  ⇒  rotation R, scale s, translation c + t − s·R·c.
  result.delta.rotation = r;
  result.delta.scale = s;
  result.delta.translation = centre + t - s * r * centre;
  update_contact();
  result.contact_score = contact_score;
  result.contact_source = contact_source;
  result.contact_region_vertices = use_region ? region_vertices : static_cast<int>(contact_vertices.size());
  result.contact_vertices = contact_vertices;
  if (input.part_map) {
    std::vector<int> count(body::kNumParts, 0);
    for (const int v : contact_vertices) {
      const int p = input.part_map->part_of_vertex(v);
      if (p >= 0 && p < body::kNumParts) ++count[p];
    }
    for (int p = 0; p < body::kNumParts; ++p)
      if (count[p] >= cfg.contact.min_part_vertices) result.contact_parts.push_back(p);
  }
  result.render_final = render_all(cam);
  result.render_side_final = render_all(side_cam);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace hoi::splat
