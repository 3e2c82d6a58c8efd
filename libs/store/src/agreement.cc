#include "hoi/store/agreement.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "hoi/body/part_map.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/image/image.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/predictions.h"
#include "hoi/store/sample_masks.h"

namespace hoi::store {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double Kappa(double observed, double expected) {
  if (std::abs(1 - expected) < 1e-12) return kNaN;
  return (observed - expected) / (1 - expected);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// annotator → value, per sample.
template <typename T>
using PerAnnotator = std::map<std::string, std::map<std::string, T>>;  // sample → annotator → T

nlohmann::json DecisionAgreement(const PerAnnotator<std::string>& by_sample) {
  std::vector<std::map<std::string, int>> items;
  std::map<std::pair<std::string, std::string>, std::pair<std::vector<std::string>, std::vector<std::string>>> pairs;
  for (const auto& [sample, who] : by_sample) {
    if (who.size() < 2) continue;
    std::map<std::string, int> counts;
    for (const auto& [a, d] : who) ++counts[d];
    items.push_back(counts);
    for (auto i = who.begin(); i != who.end(); ++i) {
      for (auto j = std::next(i); j != who.end(); ++j) {
        auto& p = pairs[{i->first, j->first}];
        p.first.push_back(i->second);
        p.second.push_back(j->second);
      }
    }
  }
  nlohmann::json out{{"items", items.size()}, {"fleiss_kappa", nullptr}, {"pairs", nlohmann::json::array()}};
  if (!items.empty()) out["fleiss_kappa"] = Number(FleissKappa(items));
  for (const auto& [names, labels] : pairs) {
    int same = 0;
    for (size_t k = 0; k < labels.first.size(); ++k) same += labels.first[k] == labels.second[k];
    out["pairs"].push_back({{"a", names.first},
                            {"b", names.second},
                            {"items", labels.first.size()},
                            {"observed_agreement", static_cast<double>(same) / labels.first.size()},
                            {"cohen_kappa", Number(CohensKappa(labels.first, labels.second))}});
  }
  return out;
}

nlohmann::json ContactAgreement(const PerAnnotator<std::vector<int>>& by_sample) {
  const auto& names = body::PartNames();
  std::vector<std::vector<std::map<std::string, int>>> per_part(names.size());
  std::set<int> chosen;
  std::map<std::pair<std::string, std::string>, std::pair<std::vector<double>, std::vector<double>>> pairs;
  int items = 0;
  for (const auto& [sample, who] : by_sample) {
    if (who.size() < 2) continue;
    ++items;
    for (size_t p = 0; p < names.size(); ++p) {
      std::map<std::string, int> counts;
      for (const auto& [a, parts] : who) {
        const bool in = std::find(parts.begin(), parts.end(), static_cast<int>(p)) != parts.end();
        ++counts[in ? "contact" : "none"];
        if (in) chosen.insert(static_cast<int>(p));
      }
      per_part[p].push_back(counts);
    }
    for (auto i = who.begin(); i != who.end(); ++i) {
      for (auto j = std::next(i); j != who.end(); ++j) {
        auto& v = pairs[{i->first, j->first}];
        v.first.push_back(Jaccard(i->second, j->second));
        v.second.push_back(F1(i->second, j->second));
      }
    }
  }
  nlohmann::json out{{"items", items}, {"parts", nlohmann::json::array()}, {"pairs", nlohmann::json::array()}};
  for (int p : chosen) {
    int positives = 0;
    for (const auto& item : per_part[p]) positives += item.count("contact") ? item.at("contact") : 0;
    out["parts"].push_back(
        {{"part", names[p]}, {"positives", positives}, {"fleiss_kappa", Number(FleissKappa(per_part[p]))}});
  }
  for (const auto& [who, v] : pairs) {
    out["pairs"].push_back({{"a", who.first},
                            {"b", who.second},
                            {"items", v.first.size()},
                            {"mean_jaccard", Number(Mean(v.first))},
                            {"mean_f1", Number(Mean(v.second))}});
  }
  return out;
}

// Object IoU of a fine pose against the sample's current object mask; NaN (with the reason in
// *why) when the sample has no camera or mask.
double ObjectIoU(const AnnotationStore& store, const std::string& sample, const ObjectPose& pose, std::string* why) {
  try {
    const SampleAssets assets = store.GetAssets(sample);
    const auto cam_from_body = CamFromBody(assets, sample);
    if (!cam_from_body || assets.image_width <= 0) {
      *why = "no camera";
      return kNaN;
    }
    const cv::Mat mask = LoadCurrentMask(store, sample, assets, "object");
    if (mask.empty()) {
      *why = "no object mask";
      return kNaN;
    }
    camera::PinholeCamera cam = camera::CameraFromJson(assets.camera);
    cam.cam_from_world_rotation = cam_from_body->rotation;
    cam.cam_from_world_translation = cam_from_body->translation;
    mesh::TriangleMesh object = LoadObjectMesh(store, sample, pose);
    object.vertices = pose.object_from_canonical.Apply(object.vertices);
    return image::MaskIoU(camera::Rasterize(cam, object).silhouette, mask);
  } catch (const std::exception& e) {
    *why = e.what();
    return kNaN;
  }
}

nlohmann::json PoseAgreement(const AnnotationStore& store, const PerAnnotator<ObjectPose>& by_sample) {
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> dt, dr, ds, diou;
  int items = 0;
  for (const auto& [sample, who] : by_sample) {
    if (who.size() < 2) continue;
    ++items;
    std::map<std::string, double> iou;
    std::map<std::string, std::string> why;
    for (const auto& [a, pose] : who) iou[a] = ObjectIoU(store, sample, pose, &why[a]);
    for (auto i = who.begin(); i != who.end(); ++i) {
      for (auto j = std::next(i); j != who.end(); ++j) {
        const ObjectPose& p = i->second;
        const ObjectPose& q = j->second;
        nlohmann::json row{{"sample", sample}, {"a", i->first}, {"b", j->first}};
        if (p.mesh_version != q.mesh_version) {
          row["skipped"] = fmt::format("different object mesh versions ({} and {})", p.mesh_version, q.mesh_version);
          rows.push_back(row);
          continue;
        }
        const double t = 100 * (p.object_from_canonical.translation - q.object_from_canonical.translation).norm();
        const double r =
            geometry::RotationAngle(p.object_from_canonical.rotation, q.object_from_canonical.rotation) * 180 / M_PI;
        const double s = std::max(p.object_from_canonical.scale, q.object_from_canonical.scale) /
                         std::min(p.object_from_canonical.scale, q.object_from_canonical.scale);
        row["translation_cm"] = t;
        row["rotation_deg"] = r;
        row["scale_ratio"] = s;
        row["object_iou_a"] = Number(iou[i->first]);
        row["object_iou_b"] = Number(iou[j->first]);
        const double d = std::abs(iou[i->first] - iou[j->first]);
        row["object_iou_difference"] = Number(d);
        if (!std::isfinite(d)) row["iou_unavailable"] = why[i->first].empty() ? why[j->first] : why[i->first];
        dt.push_back(t);
        dr.push_back(r);
        ds.push_back(s);
        if (std::isfinite(d)) diou.push_back(d);
        rows.push_back(row);
      }
    }
  }
  return {{"items", items},
          {"median_translation_cm", Number(Median(dt))},
          {"median_rotation_deg", Number(Median(dr))},
          {"median_scale_ratio", Number(Median(ds))},
          {"mean_object_iou_difference", Number(Mean(diou))},
          {"pairs", rows}};
}

}  // namespace

double CohensKappa(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  HOI_CHECK(!a.empty() && a.size() == b.size(),
            "Cohen's kappa needs two equally long, non-empty label lists ({} and {})", a.size(), b.size());
  std::map<std::string, double> pa, pb;
  int same = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    pa[a[i]] += 1;
    pb[b[i]] += 1;
    same += a[i] == b[i];
  }
  const double n = static_cast<double>(a.size());
  double expected = 0;
  for (const auto& [k, c] : pa) expected += (c / n) * (pb.count(k) ? pb[k] / n : 0);
  return Kappa(same / n, expected);
}

double FleissKappa(const std::vector<std::map<std::string, int>>& items) {
  HOI_CHECK(!items.empty(), "Fleiss' kappa needs at least one item");
  std::map<std::string, double> totals;
  double raters = 0, agreement = 0;
  for (const auto& item : items) {
    double n = 0, sq = 0;
    for (const auto& [k, c] : item) {
      HOI_CHECK(c >= 0, "Fleiss' kappa: negative count");
      n += c;
      sq += static_cast<double>(c) * c;
      totals[k] += c;
    }
    HOI_CHECK(n >= 2, "Fleiss' kappa: an item with {} rater(s) (needs two or more)", n);
    agreement += (sq - n) / (n * (n - 1));
    raters += n;
  }
  double expected = 0;
  for (const auto& [k, c] : totals) expected += (c / raters) * (c / raters);
  return Kappa(agreement / static_cast<double>(items.size()), expected);
}

double Jaccard(const std::vector<int>& a, const std::vector<int>& b) {
  const std::set<int> sa(a.begin(), a.end()), sb(b.begin(), b.end());
  std::vector<int> both;
  std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(both));
  const size_t uni = sa.size() + sb.size() - both.size();
  return uni == 0 ? 1.0 : static_cast<double>(both.size()) / static_cast<double>(uni);
}

double F1(const std::vector<int>& a, const std::vector<int>& b) {
  const std::set<int> sa(a.begin(), a.end()), sb(b.begin(), b.end());
  std::vector<int> both;
  std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(both));
  const size_t sum = sa.size() + sb.size();
  return sum == 0 ? 1.0 : 2.0 * static_cast<double>(both.size()) / static_cast<double>(sum);
}

nlohmann::json ComputeAgreement(const AnnotationStore& store) {
  PerAnnotator<std::string> human, object;
  PerAnnotator<std::vector<int>> contacts;
  PerAnnotator<ObjectPose> poses;
  for (const Sample& s : store.ListSamples()) {
    // Each annotator's own latest record (histories are oldest first).
    for (const DecisionRecord& d : store.DecisionHistory(s.name, DecisionTarget::kHuman))
      human[s.name][d.annotator] = ToString(d.decision);
    for (const DecisionRecord& d : store.DecisionHistory(s.name, DecisionTarget::kObject))
      object[s.name][d.annotator] = ToString(d.decision);
    for (const ContactParts& c : store.ContactHistory(s.name))
      if (!c.author.annotator.empty() && c.author.run_id.empty()) contacts[s.name][c.author.annotator] = c.part_ids;
    for (const ObjectPose& p : store.PoseHistory(s.name, kStageFine))
      if (!p.author.annotator.empty() && p.author.run_id.empty()) poses[s.name][p.author.annotator] = p;
  }
  return {{"store", store.path().string()},
          {"decisions", {{"human", DecisionAgreement(human)}, {"object", DecisionAgreement(object)}}},
          {"contacts", ContactAgreement(contacts)},
          {"poses", PoseAgreement(store, poses)}};
}

namespace {
std::string Cell(const nlohmann::json& v, const char* format = "{:.3f}") {
  if (v.is_null()) return "undefined";
  if (v.is_number_float()) return fmt::format(fmt::runtime(format), v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}
}  // namespace

std::string AgreementMarkdown(const nlohmann::json& r) {
  std::string md =
      fmt::format("# Inter-annotator agreement\n\nStore: `{}`\n\n## Decisions\n\n", r.at("store").get<std::string>());
  for (const char* target : {"human", "object"}) {
    const auto& d = r.at("decisions").at(target);
    md += fmt::format("**{}** — {} doubly decided samples, Fleiss' κ {}\n\n", target, d.at("items").get<int>(),
                      Cell(d.at("fleiss_kappa")));
    if (d.at("pairs").empty()) continue;
    md += "| annotators | samples | observed agreement | Cohen's κ |\n|---|---:|---:|---:|\n";
    for (const auto& p : d.at("pairs")) {
      md += fmt::format("| {} · {} | {} | {} | {} |\n", Cell(p.at("a")), Cell(p.at("b")), p.at("items").get<int>(),
                        Cell(p.at("observed_agreement")), Cell(p.at("cohen_kappa")));
    }
    md += "\n";
  }
  const auto& c = r.at("contacts");
  md += fmt::format("## Contact parts\n\n{} samples with contacts by two or more annotators\n\n",
                    c.at("items").get<int>());
  if (!c.at("parts").empty()) {
    md += "| part | positives | Fleiss' κ |\n|---|---:|---:|\n";
    for (const auto& p : c.at("parts"))
      md += fmt::format("| {} | {} | {} |\n", Cell(p.at("part")), p.at("positives").get<int>(),
                        Cell(p.at("fleiss_kappa")));
    md += "\n";
  }
  if (!c.at("pairs").empty()) {
    md += "| annotators | samples | mean Jaccard | mean F1 |\n|---|---:|---:|---:|\n";
    for (const auto& p : c.at("pairs")) {
      md += fmt::format("| {} · {} | {} | {} | {} |\n", Cell(p.at("a")), Cell(p.at("b")), p.at("items").get<int>(),
                        Cell(p.at("mean_jaccard")), Cell(p.at("mean_f1")));
    }
    md += "\n";
  }
  const auto& p = r.at("poses");
  md += fmt::format(
      "## Fine poses\n\n{} samples with fine poses by two or more annotators; median translation difference {} cm, "
      "median rotation difference {}°, median scale ratio {}, mean object IoU difference {}\n\n",
      p.at("items").get<int>(), Cell(p.at("median_translation_cm"), "{:.2f}"),
      Cell(p.at("median_rotation_deg"), "{:.2f}"), Cell(p.at("median_scale_ratio"), "{:.4f}"),
      Cell(p.at("mean_object_iou_difference"), "{:.4f}"));
  if (!p.at("pairs").empty()) {
    md +=
        "| sample | annotators | Δt (cm) | ΔR (°) | scale ratio | IoU a | IoU b | ΔIoU |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& row : p.at("pairs")) {
      if (row.contains("skipped")) {
        md += fmt::format("| {} | {} · {} | {} |||||\n", Cell(row.at("sample")), Cell(row.at("a")), Cell(row.at("b")),
                          Cell(row.at("skipped")));
        continue;
      }
      md += fmt::format("| {} | {} · {} | {} | {} | {} | {} | {} | {} |\n", Cell(row.at("sample")), Cell(row.at("a")),
                        Cell(row.at("b")), Cell(row.at("translation_cm"), "{:.2f}"),
                        Cell(row.at("rotation_deg"), "{:.2f}"), Cell(row.at("scale_ratio"), "{:.4f}"),
                        Cell(row.at("object_iou_a"), "{:.4f}"), Cell(row.at("object_iou_b"), "{:.4f}"),
                        Cell(row.at("object_iou_difference"), "{:.4f}"));
    }
  }
  return md;
}

}  // namespace hoi::store
