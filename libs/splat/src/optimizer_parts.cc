#include "hoi/splat/optimizer_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/geometry/kdtree.h"
#include "hoi/splat/losses.h"

namespace hoi::splat {

cv::Mat WorkingImage(const cv::Mat& rgb8, const cv::Size& size) {
  cv::Mat resized, f;
  if (rgb8.size() == size)
    resized = rgb8;
  else
    cv::resize(rgb8, resized, size, 0, 0, cv::INTER_AREA);
  resized.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return f;
}

cv::Mat WorkingMask(const cv::Mat& mask8, const cv::Size& size, bool soft) {
  cv::Mat bin = mask8 > 127, resized, f;
  if (bin.size() == size)
    resized = bin;
  else
    cv::resize(bin, resized, size, 0, 0, cv::INTER_AREA);
  if (!soft) resized = resized > 127;
  resized.convertTo(f, CV_32FC1, 1.0 / 255.0);
  return f;
}

Eigen::Vector3d CameraCentre(const camera::PinholeCamera& camera) {
  return -camera.cam_from_world_rotation.transpose() * camera.cam_from_world_translation;
}

namespace {

Eigen::Vector3f SampleImage(const cv::Mat& rgbf, const camera::PinholeCamera& cam, const Eigen::Vector3d& x) {
  const Eigen::Vector3d c = cam.cam_from_world_rotation * x + cam.cam_from_world_translation;
  if (c.z() <= 0) return Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  const int u = std::clamp(static_cast<int>(std::lround(cam.fx * c.x() / c.z() + cam.cx)), 0, rgbf.cols - 1);
  const int v = std::clamp(static_cast<int>(std::lround(cam.fy * c.y() / c.z() + cam.cy)), 0, rgbf.rows - 1);
  const cv::Vec3f p = rgbf.at<cv::Vec3f>(v, u);
  return Eigen::Vector3f(p[0], p[1], p[2]);
}

}  // namespace

Eigen::VectorXd MeanKnnDistance(const Points& pts, int k) {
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

InitialGaussians InitGaussians(const mesh::TriangleMesh& human, const mesh::TriangleMesh& object, const cv::Mat& img,
                               const camera::PinholeCamera& cam, const OptimizerOptions::Init& init,
                               std::uint64_t seed) {
  const int nh = human.NumVertices();
  Points obj_pts;
  Colors3 obj_col;
  if (init.object_source == "samples") {
    const mesh::SurfaceSamples s = mesh::SampleSurface(object, init.object_gaussians, seed);
    obj_pts = s.points;
    obj_col.resize(obj_pts.rows(), 3);
    for (Eigen::Index i = 0; i < obj_pts.rows(); ++i) {
      if (object.HasColors()) {
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k)
          c += s.barycentric(i, k) * object.colors.row(object.faces(s.faces(i), k)).cast<double>().transpose();
        obj_col.row(i) = c.transpose();
      } else {
        obj_col.row(i) = SampleImage(img, cam, obj_pts.row(i).transpose()).cast<double>().transpose();
      }
    }
  } else {
    const mesh::TriangleMesh dec =
        object.NumVertices() > init.object_gaussians ? mesh::Decimate(object, init.object_gaussians) : object;
    obj_pts = dec.vertices;
    obj_col.resize(obj_pts.rows(), 3);
    for (Eigen::Index i = 0; i < obj_pts.rows(); ++i) {
      if (dec.HasColors())
        obj_col.row(i) = dec.colors.row(i).cast<double>();
      else
        obj_col.row(i) = SampleImage(img, cam, obj_pts.row(i).transpose()).cast<double>().transpose();
    }
  }
  const int no = static_cast<int>(obj_pts.rows());
  const int n = nh + no;
  InitialGaussians g;
  g.num_human = nh;
  g.means.resize(n, 3);
  g.covariances.resize(n, 6);
  g.opacity_logits.resize(n);
  g.colors.resize(n, 3);
  g.means.topRows(nh) = human.vertices;
  g.means.bottomRows(no) = obj_pts;
  const std::vector<bool> back = body::BackFacingVertices(human, CameraCentre(cam));
  const Eigen::VectorXd dh = MeanKnnDistance(human.vertices, init.knn);
  const Eigen::VectorXd dob = MeanKnnDistance(obj_pts, init.knn);
  for (int i = 0; i < n; ++i) {
    const double d = i < nh ? dh(i) : dob(i - nh);
    double s2 = (i < nh ? init.human_sigma2_factor : init.object_sigma2_factor) * d * d;
    s2 = std::max(s2, 1e-10);
    g.covariances.row(i) << s2, 0, 0, s2, 0, s2;
    g.opacity_logits(i) = Logit(i < nh && back[i] ? init.backface_opacity : init.opacity);
    if (i < nh) g.colors.row(i) = SampleImage(img, cam, g.means.row(i).transpose()).cast<double>().transpose();
  }
  g.colors.bottomRows(no) = obj_col;
  return g;
}

double HoiLengthScale(const mesh::TriangleMesh& object) {
  const double volume = std::abs(mesh::SignedVolume(object));
  const Eigen::Vector3d ext = object.vertices.colwise().maxCoeff() - object.vertices.colwise().minCoeff();
  return volume > 0 ? std::cbrt(volume) : ext.maxCoeff();
}

ObjectPoseParameterisation::ObjectPoseParameterisation(const Eigen::Vector3d& centre, const camera::PinholeCamera& cam)
    : centre_(centre) {
  const Eigen::Vector3d ray0 = (centre - CameraCentre(cam)).normalized();
  Eigen::Vector3d ex = cam.cam_from_world_rotation.row(0).transpose();
  ex = (ex - ray0 * ray0.dot(ex)).normalized();
  basis_.col(0) = ex;
  basis_.col(1) = ray0.cross(ex);
  basis_.col(2) = ray0;
}

ObjectPoseParameterisation::Pose ObjectPoseParameterisation::Unpack(const Eigen::VectorXd& p) const {
  HOI_CHECK(p.size() >= 7, "ObjectPoseParameterisation: {} parameters, need at least 7", p.size());
  Pose pose;
  pose.rotation = geometry::RotationFromAxisAngle(p.segment<3>(0));
  pose.translation = basis_ * p.segment<3>(3);
  pose.scale = std::exp(p(6));
  return pose;
}

void ObjectPoseParameterisation::Apply(const Pose& pose, const Points& means0, const Covariances& cov0, int first_row,
                                       Points* means, Covariances* cov) const {
  const Eigen::Matrix3d& r = pose.rotation;
  const double s = pose.scale;
  const Eigen::Vector3d& t = pose.translation;
  for (Eigen::Index i = 0; i < means0.rows(); ++i) {
    const Eigen::Vector3d x0 = means0.row(i).transpose();
    means->row(first_row + i) = (s * r * (x0 - centre_) + centre_ + t).transpose();
    SetCovariance(*cov, static_cast<int>(first_row + i),
                  s * s * r * CovarianceMatrix(cov0, static_cast<int>(i)) * r.transpose());
  }
}

geometry::Sim3 ObjectPoseParameterisation::Delta(const Pose& pose) const {
  // x' = s·R·(x − c) + c + t  ⇒  rotation R, scale s, translation c + t − s·R·c.
  geometry::Sim3 delta;
  delta.rotation = pose.rotation;
  delta.scale = pose.scale;
  delta.translation = centre_ + pose.translation - pose.scale * pose.rotation * centre_;
  return delta;
}

void ObjectPoseParameterisation::AddPointGradient(const Pose& pose, const Eigen::Vector3d& x, const Eigen::Vector3d& g,
                                                  bool to_scale, Gradient* out) const {
  const Eigen::Vector3d y = x - centre_ - pose.translation;
  out->translation += g;
  if (to_scale) out->log_scale += g.dot(y);
  out->rotation += y.cross(g);
}

void ObjectPoseParameterisation::AddCovarianceGradient(const Eigen::Matrix3d& sg, const Eigen::Matrix3d& gs,
                                                       Gradient* out) {
  out->log_scale += 2.0 * (gs.cwiseProduct(sg)).sum();
  const Eigen::Matrix3d m = sg * gs - gs * sg;
  out->rotation += Eigen::Vector3d(m(1, 2) - m(2, 1), m(2, 0) - m(0, 2), m(0, 1) - m(1, 0));
}

void ObjectPoseParameterisation::AddGaussianGradients(const Pose& pose, const Points& means, const Covariances& cov,
                                                      const Points& g_means, const Covariances& g_cov, int first_row,
                                                      int count, Gradient* out) const {
  for (int i = first_row; i < first_row + count; ++i) {
    AddPointGradient(pose, means.row(i).transpose(), g_means.row(i).transpose(), true, out);
    AddCovarianceGradient(CovarianceMatrix(cov, i), CovarianceGradientMatrix(g_cov, i), out);
  }
}

Eigen::Matrix<double, 7, 1> ObjectPoseParameterisation::ParameterGradient(const Eigen::VectorXd& p,
                                                                          const Gradient& g) const {
  Eigen::Matrix<double, 7, 1> out;
  out.segment<3>(0) = geometry::So3LeftJacobian(p.segment<3>(0)).transpose() * g.rotation;
  out.segment<3>(3) = basis_.transpose() * g.translation;  // translation in (image x, image y, ray)
  out(6) = g.log_scale;
  return out;
}

cv::Mat VisibilityWeight(const cv::Mat& other, int dilate_px) {
  HOI_CHECK(dilate_px >= 0, "VisibilityWeight: dilate_px {} < 0", dilate_px);
  cv::Mat m = other.clone();
  if (dilate_px > 0) {
    const int k = 2 * dilate_px + 1;
    cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
  }
  return cv::Mat(1.0 - m);
}

RenderTargets MakeRenderTargets(const cv::Mat& image8, const cv::Mat& human_mask8, const cv::Mat& object_mask8,
                                const cv::Size& size, const OptimizerOptions::RenderLoss& options) {
  RenderTargets t;
  t.image = WorkingImage(image8, size);
  t.human_mask = WorkingMask(human_mask8, size, options.soft_masks);
  t.object_mask = WorkingMask(object_mask8, size, options.soft_masks);
  cv::Mat mask_all = cv::max(t.human_mask, t.object_mask);
  HOI_CHECK(cv::countNonZero(t.object_mask) > 0, "OptimizeHoi: the object mask is empty at {}x{}", size.width,
            size.height);
  if (options.occlusion.human) t.visible[1] = VisibilityWeight(t.object_mask, options.occlusion.dilate_px);
  if (options.occlusion.object) t.visible[2] = VisibilityWeight(t.human_mask, options.occlusion.dilate_px);
  const cv::Mat* target_mask[3] = {&mask_all, &t.human_mask, &t.object_mask};
  for (int k = 0; k < 3; ++k) {
    // Own buffers: the spill calibration writes into mask, never into the working masks.
    t.mask[k] = t.visible[k].empty() ? target_mask[k]->clone() : cv::Mat(target_mask[k]->mul(t.visible[k]));
    cv::Mat m3;
    cv::cvtColor(t.mask[k], m3, cv::COLOR_GRAY2RGB);
    t.color[k] = t.image.mul(m3);
  }
  return t;
}

void CalibrateSpill(const RenderImages& r0, const cv::Mat& s0, const cv::Mat& visible, cv::Mat* mask, cv::Mat* color) {
  cv::Mat da = r0.alpha - s0, outside = 1.0 - s0;
  if (!visible.empty()) {
    da = da.mul(visible);
    outside = outside.mul(visible);
  }
  *mask = cv::min(cv::max(*mask + da, 0.0), 1.0);
  cv::Mat o3;
  cv::cvtColor(outside, o3, cv::COLOR_GRAY2RGB);
  *color = *color + r0.color.mul(o3);
}

void RenderTerms(const OptimizerOptions::RenderLoss& o, const RenderImages (&out)[3], const RenderTargets& t,
                 LossTerms* terms, RenderTermGradients* grads) {
  static const char* const kNames[3] = {"all", "human", "object"};
  cv::Mat* g_color = grads->color;
  cv::Mat* g_alpha = grads->alpha;
  cv::Mat pred_color[3], pred_alpha[3];  // the renders as the render terms see them (w·render)
  for (int k = 0; k < 3; ++k) {
    const cv::Size size = out[k].alpha.size();
    pred_color[k] = out[k].color;
    pred_alpha[k] = out[k].alpha;
    if (!t.visible[k].empty()) {
      cv::Mat w3;
      cv::cvtColor(t.visible[k], w3, cv::COLOR_GRAY2RGB);
      // New buffers (assigning the product to a Mat that shares out[k] would overwrite the render).
      pred_color[k] = cv::Mat(out[k].color.mul(w3));
      pred_alpha[k] = cv::Mat(out[k].alpha.mul(t.visible[k]));
    }
    g_color[k] = cv::Mat::zeros(size, CV_32FC3);
    g_alpha[k] = cv::Mat::zeros(size, CV_32FC1);
    cv::Mat g;
    if (o.l1[k] > 0) {
      terms->Add(std::string("l1_") + kNames[k], o.l1[k] * L1Loss(pred_color[k], t.color[k], &g));
      g_color[k] += o.l1[k] * g;
    }
    if (o.ssim[k] > 0) {
      terms->Add(std::string("ssim_") + kNames[k], o.ssim[k] * DssimLoss(pred_color[k], t.color[k], &g));
      g_color[k] += o.ssim[k] * g;
    }
    if (o.mask[k] > 0) {
      terms->Add(std::string("mask_") + kNames[k], o.mask[k] * MaskL2Loss(pred_alpha[k], t.mask[k], &g));
      g_alpha[k] += o.mask[k] * g;
    }
  }
  if (o.centroid > 0) {
    cv::Mat g;
    terms->Add("centroid", o.centroid * CentroidLoss(pred_alpha[2], t.mask[2], &g));
    g_alpha[2] += o.centroid * g;
  }
  if (o.area > 0) {
    cv::Mat g;
    terms->Add("area", o.area * AreaLoss(pred_alpha[2], t.mask[2], &g));
    g_alpha[2] += o.area * g;
  }
  // Chain through w·render: the gradients of the occluded pixels vanish.
  for (int k = 0; k < 3; ++k) {
    if (t.visible[k].empty()) continue;
    cv::Mat w3;
    cv::cvtColor(t.visible[k], w3, cv::COLOR_GRAY2RGB);
    g_color[k] = g_color[k].mul(w3);
    g_alpha[k] = g_alpha[k].mul(t.visible[k]);
  }
}

ContactScore ScoreContact(const Points& human_v, const Eigen::VectorXd& logits, const Points& op,
                          const OptimizerOptions::ContactScore& options, double size_m) {
  const Eigen::Index nh = human_v.rows();
  HOI_CHECK(logits.size() >= nh, "ScoreContact: {} opacity logits for {} human vertices", logits.size(), nh);
  const geometry::KdTree tree(op);
  Eigen::VectorXi idx;
  Eigen::VectorXd dist;
  tree.NearestAll(human_v, &idx, &dist);
  Eigen::VectorXd alpha(nh);
  for (Eigen::Index i = 0; i < nh; ++i) alpha(i) = Sigmoid(logits(i));
  auto norm01 = [](const Eigen::VectorXd& v) {
    const double lo = v.minCoeff(), hi = v.maxCoeff();
    return hi > lo ? Eigen::VectorXd((v.array() - lo) / (hi - lo)) : Eigen::VectorXd(Eigen::VectorXd::Zero(v.size()));
  };
  ContactScore c;
  c.score = options.w_alpha * norm01(alpha) + options.w_d * norm01(dist);
  // Optionally only vertices within max_distance_factor·Size of the object (0: no bound).
  const double max_d =
      options.max_distance_factor > 0 ? options.max_distance_factor * size_m : std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < nh; ++i)
    if (c.score(i) < options.tau && dist(i) <= max_d) c.vertices.push_back(static_cast<int>(i));
  return c;
}

std::vector<std::vector<int>> FacingRegion(std::vector<std::vector<int>> parts, const Eigen::VectorXd& score,
                                           double facing_fraction) {
  for (auto& part : parts) {
    if (part.empty()) continue;
    const auto k =
        static_cast<std::ptrdiff_t>(std::max<long>(1, std::lround(facing_fraction * static_cast<double>(part.size()))));
    std::nth_element(part.begin(), part.begin() + (k - 1), part.end(),
                     [&](int a, int b) { return score(a) < score(b) || (score(a) == score(b) && a < b); });
    part.resize(static_cast<std::size_t>(k));
  }
  return parts;
}

std::vector<std::vector<int>> PartRegion(const body::PartMap& part_map, const std::vector<int>& part_ids) {
  const std::vector<std::vector<int>> by_part = part_map.VerticesOfParts();
  std::vector<std::vector<int>> parts;
  for (const int p : part_ids)
    if (!by_part[p].empty()) parts.push_back(by_part[p]);
  return parts;
}

std::vector<int> ContactParts(const body::PartMap& part_map, const std::vector<int>& vertices, int min_part_vertices) {
  std::vector<int> count(body::kNumParts, 0), parts;
  for (const int v : vertices) {
    const int p = part_map.part_of_vertex(v);
    if (p >= 0 && p < body::kNumParts) ++count[p];
  }
  for (int p = 0; p < body::kNumParts; ++p)
    if (count[p] >= min_part_vertices) parts.push_back(p);
  return parts;
}

void HoiTerms(const OptimizerOptions::HoiLoss& cfg, const HoiTermsInput& in, LossTerms* terms, cv::Mat* alpha_human,
              HoiTermGradients* g) {
  const Points& op = *in.object_points;
  const Points& human_v = *in.human_vertices;
  const int no = static_cast<int>(op.rows());
  const int nh = static_cast<int>(human_v.rows());
  const double size_m = in.length_scale;
  g->object_points = Points::Zero(no, 3);
  g->contact_points.resize(0, 3);
  g->surface_points.clear();
  g->human_points.resize(0, 3);
  if (in.human_gradients) g->human_points.setZero(nh, 3);
  // Object Gaussians inside the human (InsideDepthLoss), shared by collision and the barrier.
  double inside_loss = -1;
  Points inside_grad;
  std::vector<int> inside_idx;
  if (cfg.depth.enabled && cfg.depth.weight > 0) {
    OrdinalDepthOptions o{cfg.depth.coverage, cfg.depth.clamp_m};
    cv::Mat gdh, gah, gdo, gao;
    const double l =
        OrdinalDepthLoss(in.human_render->depth, in.human_render->alpha, in.object_render->depth,
                         in.object_render->alpha, *in.human_mask, *in.object_mask, o, &gdh, &gah, &gdo, &gao);
    terms->Add("depth", cfg.depth.weight * l);
    g->depth_human = cfg.depth.weight * gdh;
    *alpha_human += cfg.depth.weight * gah;
    g->depth_object = cfg.depth.weight * gdo;
    g->alpha_object = cfg.depth.weight * gao;
  }
  if (cfg.collision.enabled && cfg.collision.weight > 0) {
    // Object Gaussians inside the human.
    const double l1 = InsideDepthLoss(*in.human_query, op, &inside_grad, nullptr, &inside_idx);
    inside_loss = l1;
    g->object_points += (cfg.collision.weight / size_m) * inside_grad;
    // Human vertices inside the object: tested in the initial object frame, where the object
    // mesh query lives; near the object's box only.
    const Eigen::Matrix3d& r = in.pose.rotation;
    const double s = in.pose.scale;
    const Eigen::Vector3d& t = in.pose.translation;
    const Eigen::Vector3d& centre = in.centre;
    const Eigen::Vector3d lo = in.object->vertices.colwise().minCoeff().transpose();
    const Eigen::Vector3d hi = in.object->vertices.colwise().maxCoeff().transpose();
    std::vector<int> near;
    Points hin(nh, 3);
    for (int i = 0; i < nh; ++i) {
      const Eigen::Vector3d h = human_v.row(i).transpose();
      const Eigen::Vector3d m = r.transpose() * (h - centre - t) / s + centre;
      if ((m.array() >= lo.array()).all() && (m.array() <= hi.array()).all()) {
        hin.row(static_cast<Eigen::Index>(near.size())) = m.transpose();
        near.push_back(i);
      }
    }
    hin.conservativeResize(static_cast<Eigen::Index>(near.size()), 3);
    Points closest;
    std::vector<int> inside;
    double l2 = 0;
    if (!near.empty()) {
      InsideDepthLoss(*in.object_query, hin, nullptr, &closest, &inside);
      for (const int j : inside) {
        const Eigen::Vector3d h = human_v.row(near[j]).transpose();
        const Eigen::Vector3d q = s * r * (closest.row(j).transpose() - centre) + centre + t;
        const double d = (h - q).norm();
        l2 += d;
        if (d > 1e-12) g->surface_points.push_back({q, -(cfg.collision.weight / size_m) * (h - q) / (d * nh)});
        if (d > 1e-12 && in.human_gradients)
          g->human_points.row(near[j]) += ((cfg.collision.weight / size_m) * (h - q) / (d * nh)).transpose();
      }
      l2 /= nh;
    }
    terms->Add("collision", cfg.collision.weight * (l1 + l2) / size_m);
  }
  const OptimizerOptions::HoiLoss::Contact& contact = cfg.contact;
  if (in.use_region) {
    // The annotated region: each part's closest vertex is pulled onto the object surface
    // (PartContactLoss), at a weight ramped up over the first ramp_iters iterations of stage 2;
    // the barrier pushes object Gaussians inside the human out with barrier times the pull's
    // strength (the mean over the inside points, so it does not fade when few are inside): a
    // wrong region cannot drag the object through the body.
    const int it2 = in.stage2_iteration;
    const double ramp =
        contact.annotated.ramp_iters > 0 ? std::min(1.0, (it2 + 1.0) / contact.annotated.ramp_iters) : 1.0;
    const double w = contact.annotated.weight * ramp;
    if (w > 0) {
      const geometry::KdTree tree(op);
      Points g_to, g_from;
      const double l =
          PartContactLoss(human_v, *in.region_parts, tree, op, contact.annotated.delta_m,
                          contact.annotated.closest_fraction, in.human_gradients ? &g_from : nullptr, &g_to);
      terms->Add("contact", w * l / size_m);
      g->contact_points = (w / size_m) * g_to;
      if (in.human_gradients) g->human_points += (w / size_m) * g_from;
      if (contact.annotated.barrier > 0) {
        if (inside_loss < 0) inside_loss = InsideDepthLoss(*in.human_query, op, &inside_grad, nullptr, &inside_idx);
        if (!inside_idx.empty()) {
          const double f = static_cast<double>(no) / static_cast<double>(inside_idx.size());
          terms->Add("contact_barrier", w * contact.annotated.barrier * f * inside_loss / size_m);
          g->object_points += (w * contact.annotated.barrier * f / size_m) * inside_grad;
        }
      }
    }
  } else if (contact.enabled && contact.weight > 0) {
    const std::vector<int>& vertices = *in.predicted_vertices;
    if (!vertices.empty()) {
      Points from(static_cast<Eigen::Index>(vertices.size()), 3);
      for (std::size_t j = 0; j < vertices.size(); ++j)
        from.row(static_cast<Eigen::Index>(j)) = human_v.row(vertices[j]);
      const geometry::KdTree tree(op);
      Points g_to, g_from;
      const double l = ChamferToLoss(from, tree, op, in.human_gradients ? &g_from : nullptr, &g_to);
      terms->Add("contact", contact.weight * l / (size_m * size_m));
      g->contact_points = (contact.weight / (size_m * size_m)) * g_to;
      if (in.human_gradients)
        for (std::size_t j = 0; j < vertices.size(); ++j)
          g->human_points.row(vertices[j]) +=
              (contact.weight / (size_m * size_m)) * g_from.row(static_cast<Eigen::Index>(j));
    }
  }
}

}  // namespace hoi::splat
