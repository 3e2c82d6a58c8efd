#include "hoi/splat/optimizer_options.h"

#include <fmt/format.h>

#include <type_traits>
#include <utility>

#include "hoi/core/error.h"

namespace hoi::splat {

using nlohmann::json;

namespace {

// The one list of keys: calls f(json pointer, field) for every field, in default.json's order.
template <class F>
void VisitFields(OptimizerOptions& o, F&& f) {
  f("/image_long_side", o.image_long_side);
  f("/seed", o.seed);
  f("/iterations/stage1", o.iterations.stage1);
  f("/iterations/stage2", o.iterations.stage2);
  f("/iterations/pose_warmup", o.iterations.pose_warmup);
  auto& in = o.init;
  f("/init/object_gaussians", in.object_gaussians);
  f("/init/object_source", in.object_source);
  f("/init/knn", in.knn);
  f("/init/human_sigma2_factor", in.human_sigma2_factor);
  f("/init/object_sigma2_factor", in.object_sigma2_factor);
  f("/init/opacity", in.opacity);
  f("/init/backface_opacity", in.backface_opacity);
  auto& lr = o.learning_rates;
  f("/learning_rates/rotation", lr.rotation);
  f("/learning_rates/translation", lr.translation);
  f("/learning_rates/translation_ray", lr.translation_ray);
  f("/learning_rates/scale", lr.scale);
  f("/learning_rates/opacity", lr.opacity);
  f("/learning_rates/color", lr.color);
  f("/learning_rates/body_pose", lr.body_pose);
  auto& le = o.learn;
  f("/learn/rotation", le.rotation);
  f("/learn/translation", le.translation);
  f("/learn/scale", le.scale);
  f("/learn/opacity", le.opacity);
  f("/learn/color", le.color);
  f("/learn/body_pose", le.body_pose);
  f("/learn/body_pose_from_hoi", le.body_pose_from_hoi);
  auto& r = o.render_loss;
  for (auto [name, w] : {std::pair{"l1", &r.l1}, std::pair{"mask", &r.mask}, std::pair{"ssim", &r.ssim}}) {
    const std::string base = fmt::format("/render_loss/{}/", name);
    f(base + "all", w->all);
    f(base + "human", w->human);
    f(base + "object", w->object);
  }
  f("/render_loss/centroid", r.centroid);
  f("/render_loss/area", r.area);
  f("/render_loss/occlusion/object", r.occlusion.object);
  f("/render_loss/occlusion/human", r.occlusion.human);
  f("/render_loss/occlusion/dilate_px", r.occlusion.dilate_px);
  f("/render_loss/along_ray", r.along_ray);
  f("/render_loss/soft_masks", r.soft_masks);
  f("/render_loss/calibrate_spill", r.calibrate_spill);
  auto& h = o.hoi_loss;
  f("/hoi_loss/depth/enabled", h.depth.enabled);
  f("/hoi_loss/depth/weight", h.depth.weight);
  f("/hoi_loss/depth/coverage", h.depth.coverage);
  f("/hoi_loss/depth/clamp_m", h.depth.clamp_m);
  f("/hoi_loss/collision/enabled", h.collision.enabled);
  f("/hoi_loss/collision/weight", h.collision.weight);
  auto& c = h.contact;
  f("/hoi_loss/contact/enabled", c.enabled);
  f("/hoi_loss/contact/source", c.source);
  f("/hoi_loss/contact/weight", c.weight);
  f("/hoi_loss/contact/annotated/weight", c.annotated.weight);
  f("/hoi_loss/contact/annotated/barrier", c.annotated.barrier);
  f("/hoi_loss/contact/annotated/ramp_iters", c.annotated.ramp_iters);
  f("/hoi_loss/contact/annotated/delta_m", c.annotated.delta_m);
  f("/hoi_loss/contact/annotated/closest_fraction", c.annotated.closest_fraction);
  f("/hoi_loss/contact/annotated/facing_fraction", c.annotated.facing_fraction);
  f("/hoi_loss/contact/annotated/separate_ray_step", c.annotated.separate_ray_step);
  f("/hoi_loss/contact/depth_init/enabled", c.depth_init.enabled);
  f("/hoi_loss/contact/depth_init/range_m", c.depth_init.range_m);
  f("/hoi_loss/contact/depth_init/step_m", c.depth_init.step_m);
  f("/hoi_loss/contact/depth_init/tolerance_m", c.depth_init.tolerance_m);
  f("/hoi_loss/contact/depth_init/min_gap_m", c.depth_init.min_gap_m);
  f("/hoi_loss/contact/depth_init/min_closing", c.depth_init.min_closing);
  f("/hoi_loss/pose_prior/weight", h.pose_prior.weight);
  f("/limits/scale_ratio", o.limits.scale_ratio);
  f("/contact/w_alpha", o.contact.w_alpha);
  f("/contact/w_d", o.contact.w_d);
  f("/contact/tau", o.contact.tau);
  f("/contact/min_part_vertices", o.contact.min_part_vertices);
  f("/contact/max_distance_factor", o.contact.max_distance_factor);
}

// "/hoi_loss/contact/weight" → "hoi_loss.contact.weight", the name the messages and --set use.
std::string DottedKey(const std::string& pointer) {
  std::string key = pointer.substr(1);
  for (char& ch : key)
    if (ch == '/') ch = '.';
  return key;
}

template <class T>
void Read(const json& config, const std::string& pointer, T& field) {
  const json::json_pointer ptr(pointer);
  HOI_CHECK(config.contains(ptr), "optimizer config: {} is missing", DottedKey(pointer));
  const json& v = config.at(ptr);
  if constexpr (std::is_same_v<T, bool>) {
    HOI_CHECK(v.is_boolean(), "optimizer config: {} must be true or false (got {})", DottedKey(pointer), v.dump());
  } else if constexpr (std::is_same_v<T, std::string>) {
    HOI_CHECK(v.is_string(), "optimizer config: {} must be a string (got {})", DottedKey(pointer), v.dump());
  } else if constexpr (std::is_integral_v<T>) {
    HOI_CHECK(v.is_number_integer() && (std::is_signed_v<T> || v.is_number_unsigned()),
              "optimizer config: {} must be an integer{} (got {})", DottedKey(pointer),
              std::is_signed_v<T> ? "" : " >= 0", v.dump());
  } else {
    HOI_CHECK(v.is_number(), "optimizer config: {} must be a number (got {})", DottedKey(pointer), v.dump());
  }
  field = v.get<T>();
}

}  // namespace

bool OptimizerOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string message) {
    if (error) *error = "optimizer config: " + std::move(message);
    return false;
  };
  if (image_long_side < 16) return fail(fmt::format("image_long_side must be >= 16 (got {})", image_long_side));
  if (iterations.stage1 < 0 || iterations.stage2 < 0 || iterations.pose_warmup < 0)
    return fail("iterations must be >= 0");
  if (init.object_gaussians < 16) return fail("init.object_gaussians must be >= 16");
  if (init.object_source != "samples" && init.object_source != "vertices")
    return fail(fmt::format("init.object_source must be 'samples' or 'vertices' (got '{}')", init.object_source));
  if (init.knn < 1) return fail("init.knn must be >= 1");
  if (!(init.opacity > 0 && init.opacity < 1 && init.backface_opacity > 0 && init.backface_opacity < 1))
    return fail("init opacities must lie in (0, 1)");
  if (render_loss.occlusion.dilate_px < 0) return fail("render_loss.occlusion.dilate_px must be >= 0");
  const auto& c = hoi_loss.contact;
  if (c.source != "auto" && c.source != "annotated" && c.source != "predicted" && c.source != "both")
    return fail(fmt::format("hoi_loss.contact.source must be auto, annotated, predicted or both (got '{}')", c.source));
  if (!(c.depth_init.range_m >= 0 && c.depth_init.step_m > 0 && c.depth_init.tolerance_m >= 0))
    return fail("hoi_loss.contact.depth_init needs range_m >= 0, step_m > 0, tolerance_m >= 0");
  if (!(c.depth_init.min_gap_m >= 0 && c.depth_init.min_closing >= 0 && c.depth_init.min_closing <= 1))
    return fail(fmt::format("hoi_loss.contact.depth_init needs min_gap_m >= 0 and min_closing in [0, 1] (got {}, {})",
                            c.depth_init.min_gap_m, c.depth_init.min_closing));
  if (!(c.annotated.closest_fraction > 0 && c.annotated.closest_fraction <= 1))
    return fail(fmt::format("hoi_loss.contact.annotated.closest_fraction must lie in (0, 1] (got {})",
                            c.annotated.closest_fraction));
  if (!(c.annotated.weight >= 0 && c.annotated.barrier >= 0 && c.annotated.ramp_iters >= 0))
    return fail("hoi_loss.contact.annotated weight, barrier and ramp_iters must be >= 0");
  if (!(c.annotated.delta_m > 0))
    return fail(fmt::format("hoi_loss.contact.annotated.delta_m must be > 0 (got {})", c.annotated.delta_m));
  if (!(c.annotated.facing_fraction > 0 && c.annotated.facing_fraction <= 1))
    return fail(fmt::format("hoi_loss.contact.annotated.facing_fraction must lie in (0, 1] (got {})",
                            c.annotated.facing_fraction));
  if (!(learning_rates.body_pose >= 0))
    return fail(fmt::format("learning_rates.body_pose must be >= 0 (got {})", learning_rates.body_pose));
  if (!(hoi_loss.pose_prior.weight >= 0))
    return fail(fmt::format("hoi_loss.pose_prior.weight must be >= 0 (got {})", hoi_loss.pose_prior.weight));
  if (!(contact.max_distance_factor >= 0)) return fail("contact.max_distance_factor must be >= 0");
  if (!(limits.scale_ratio >= 1.0))
    return fail(fmt::format("limits.scale_ratio must be >= 1 (got {})", limits.scale_ratio));
  return true;
}

OptimizerOptions OptimizerOptions::FromJson(const json& config) {
  HOI_CHECK(config.is_object(), "optimizer config: must be a JSON object (got {})", config.type_name());
  OptimizerOptions o;
  VisitFields(o, [&](const std::string& pointer, auto& field) { Read(config, pointer, field); });
  std::string error;
  HOI_CHECK(o.IsValid(&error), "{}", error);
  return o;
}

json OptimizerOptions::ToJson() const {
  json j = json::object();
  OptimizerOptions copy = *this;
  VisitFields(copy, [&](const std::string& pointer, const auto& field) { j[json::json_pointer(pointer)] = field; });
  return j;
}

bool operator==(const OptimizerOptions& a, const OptimizerOptions& b) { return a.ToJson() == b.ToJson(); }

ExecutionOptions ExecutionFromJson(const json& config) {
  ExecutionOptions e;
  HOI_CHECK(config.is_object() && config.contains("threads") && config.at("threads").is_number_integer() &&
                config.at("threads").get<int>() >= 0,
            "optimizer config: threads must be an integer >= 0 (got {})",
            config.is_object() && config.contains("threads") ? config.at("threads").dump() : "nothing");
  e.threads = config.at("threads").get<int>();
  return e;
}

}  // namespace hoi::splat
