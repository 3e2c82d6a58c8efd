#include "hoi/metrics/sample_evaluator.h"

#include <cmath>
#include <functional>

#include "hoi/core/error.h"
#include "hoi/image/image.h"
#include "hoi/metrics/projection.h"

namespace hoi::metrics {

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {
      "size_m", "scale", "translation_cm", "translation_ray_cm", "translation_image_cm", "rotation_frobenius",
      "rotation_deg", "chamfer_cm", "co2", "collision", "contact", "collision_object_in_human_m",
      "collision_human_in_object_m", "contact_m", "contact_parts", "intersecting_pairs", "collision_grid_m",
      "iou_human", "iou_object", "iou_human_object",
      // Predictions from files (hoi-eval --predictions): the posed mesh's registration residual
      // and the predicted contact parts against the annotated ones.
      "registration_rms_mm", "contact_precision", "contact_recall", "contact_f1", "contact_tp", "contact_fp",
      "contact_fn",
      // Per-vertex contact labels against the reference pose's contact vertices (§8).
      "contact_vertex_precision", "contact_vertex_recall", "contact_vertex_f1", "contact_vertex_tp",
      "contact_vertex_fp", "contact_vertex_fn", "contact_vertex_geodesic_cm", "contact_vertex_geodesic_missed_cm",
      "contact_vertex_geodesic_unreachable",
      // A predicted SMPL-X human against the sample's (§7).
      "human_mpjpe_mm", "human_pa_mpjpe_mm", "human_mpvpe_mm", "human_pa_mpvpe_mm", "iou_human_pred",
      // BOP-style (docs/metrics.md §2b).
      "add_cm", "adds_cm", "mssd_cm", "mssd_rel", "mspd_px"};
  return names;
}

SampleEvaluator::SampleEvaluator(SampleData data, const MetricOptions& options)
    : data_(std::move(data)), options_(options) {
  const std::string& n = data_.name;
  HOI_CHECK(data_.object_canonical.NumFaces() > 0, "sample {}: empty object mesh ({} vertices, {} faces)", n,
            data_.object_canonical.NumVertices(), data_.object_canonical.NumFaces());
  HOI_CHECK(data_.human.NumFaces() > 0, "sample {}: empty human mesh ({} vertices, {} faces)", n,
            data_.human.NumVertices(), data_.human.NumFaces());
  try {
    canonical_size_ = ObjectSize(data_.object_canonical, "sample " + n + ": object mesh");
  } catch (const Error& e) {
    size_error_ = e.what();
  }
  pose_ = std::make_unique<ObjectPoseEvaluator>(data_.object_canonical, options_.pose, "sample " + n + ": object mesh");
  bop_ = std::make_unique<BopEvaluator>(data_.object_canonical.vertices);
  collision_ =
      std::make_unique<CollisionEvaluator>(data_.human, data_.object_canonical, pose_->Samples(), options_.collision);
  if (!data_.camera) {
    iou_error_ = fmt::format("sample {} has no camera", n);
  } else if (data_.human_mask.empty() || data_.object_mask.empty()) {
    iou_error_ = fmt::format("sample {} has no {} mask", n, data_.human_mask.empty() ? "human (person)" : "object");
  } else {
    try {
      data_.camera->Validate("sample " + n + ": camera");
      image::CheckSameSize(data_.human_mask, data_.camera->width, data_.camera->height,
                           "sample " + n + ": person mask");
      image::CheckSameSize(data_.object_mask, data_.camera->width, data_.camera->height,
                           "sample " + n + ": object mask");
      human_silhouette_ = Silhouette(*data_.camera, data_.human, options_.raster_threads);
    } catch (const Error& e) {
      iou_error_ = e.what();
    }
  }
}

SampleEvaluator::~SampleEvaluator() = default;

SampleMetrics SampleEvaluator::Evaluate(const geometry::Sim3& pose,
                                        const std::optional<geometry::Sim3>& reference) const {
  SampleMetrics m;
  auto guarded = [&m](const char* group, const std::function<void()>& body) {
    try {
      body();
    } catch (const Error& e) {
      m.errors.push_back(fmt::format("{}: {}", group, e.what()));
    }
  };
  if (!pose.IsValid()) {
    m.errors.push_back(fmt::format("pose: sample {}: not a valid similarity (scale {})", data_.name, pose.scale));
    return m;
  }
  std::optional<double> size;
  if (canonical_size_) {
    size = pose.scale * *canonical_size_;
    m.values["size_m"] = *size;
  } else {
    m.errors.push_back("size: " + size_error_);
  }
  if (reference) {
    guarded("pose", [&] {
      const PoseErrors e = pose_->Evaluate(pose, *reference);
      m.values["scale"] = e.scale;
      m.values["translation_cm"] = e.translation_cm;
      m.values["rotation_frobenius"] = e.rotation_frobenius;
      m.values["rotation_deg"] = e.rotation_deg;
      m.values["chamfer_cm"] = e.chamfer_cm;
      const Symmetry* sym = data_.symmetry ? &*data_.symmetry : nullptr;
      const BopErrors b = bop_->Evaluate(pose, *reference, sym, data_.camera);
      m.values["add_cm"] = b.add_cm;
      m.values["adds_cm"] = b.adds_cm;
      m.values["mssd_cm"] = b.mssd_cm;
      m.values["mssd_rel"] = b.mssd_cm / b.diameter_cm;
      if (b.mspd_px) m.values["mspd_px"] = *b.mspd_px;
      if (sym) {  // rotation modulo the symmetry; Frobenius from the angle: 2√2·sin(θ/2)
        m.values["rotation_deg"] = b.rotation_sym_deg;
        m.values["rotation_frobenius"] = 2 * std::sqrt(2.0) * std::sin(b.rotation_sym_deg * M_PI / 360);
      }
      if (data_.camera) {  // the split needs the camera; without one the IoU group names it
        const camera::PinholeCamera& cam = *data_.camera;
        const Eigen::Vector3d eye = -cam.cam_from_world_rotation.transpose() * cam.cam_from_world_translation;
        const RayTranslationErrors r =
            SplitTranslationAlongRay(pose * pose_->CanonicalCentroid(), *reference * pose_->CanonicalCentroid(), eye);
        m.values["translation_ray_cm"] = r.along_ray_cm;
        m.values["translation_image_cm"] = r.across_ray_cm;
      }
    });
  }
  std::optional<double> collision, contact;
  guarded("collision", [&] {
    HOI_CHECK(size.has_value(), "sample {}: needs the object Size", data_.name);
    const CollisionResult c = collision_->Evaluate(pose, *size);
    collision = c.value;
    m.values["collision"] = c.value;
    m.values["collision_object_in_human_m"] = c.object_in_human_m;
    m.values["collision_human_in_object_m"] = c.human_in_object_m;
    if (c.intersecting_pairs >= 0) m.values["intersecting_pairs"] = c.intersecting_pairs;
    if (std::isfinite(c.grid_sum_m)) m.values["collision_grid_m"] = c.grid_sum_m;
  });
  guarded("contact", [&] {
    HOI_CHECK(size.has_value(), "sample {}: needs the object Size", data_.name);
    HOI_CHECK(data_.part_map != nullptr, "sample {}: no body part map", data_.name);
    HOI_CHECK(data_.contact_parts.has_value(), "sample {}: no contact parts annotated", data_.name);
    const geometry::Points human_in_object = pose.Inverse().Apply(data_.human.vertices);
    const ContactResult c = ContactDistance(human_in_object, *data_.part_map, *data_.contact_parts,
                                            collision_->ObjectQuery(), pose.scale, *size, options_.contact);
    contact = c.value;
    m.values["contact"] = c.value;
    m.values["contact_m"] = c.raw_m;
    m.values["contact_parts"] = static_cast<double>(c.parts.size());
  });
  if (collision && contact) m.values["co2"] = Co2(*collision, *contact, options_.squash);
  guarded("iou", [&] {
    if (!iou_error_.empty()) HOI_THROW("{}", iou_error_);
    const mesh::TriangleMesh object = data_.object_canonical.Transformed(pose);
    const ProjectionIoU iou =
        ProjectionIoUFromSilhouettes(human_silhouette_, Silhouette(*data_.camera, object, options_.raster_threads),
                                     data_.human_mask, data_.object_mask);
    m.values["iou_human"] = iou.human;
    m.values["iou_object"] = iou.object;
    m.values["iou_human_object"] = iou.human_object;
  });
  return m;
}

}  // namespace hoi::metrics
