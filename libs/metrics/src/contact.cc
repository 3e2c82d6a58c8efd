#include "hoi/metrics/contact.h"

#include <bitset>
#include <cmath>
#include <limits>
#include <set>

#include "hoi/core/error.h"
#include "hoi/geometry/mesh_geodesic.h"

namespace hoi::metrics {

namespace {

std::bitset<body::kNumParts> ToBits(const std::vector<int>& ids, const char* what, std::size_t sample) {
  std::bitset<body::kNumParts> bits;
  for (int id : ids) {
    HOI_CHECK(id >= 0 && id < body::kNumParts, "{} contact parts of sample {}: part id {} is outside [0, {})", what,
              sample, id, body::kNumParts);
    bits.set(static_cast<std::size_t>(id));
  }
  return bits;
}

}  // namespace

ContactResult ContactDistance(const geometry::Points& human_vertices_in_query, const body::PartMap& part_map,
                              const std::vector<int>& parts, const geometry::MeshQuery& object_query,
                              double distance_scale, double size, const ContactOptions& options) {
  HOI_CHECK(std::isfinite(size) && size > 0, "contact: object Size must be positive, got {}", size);
  HOI_CHECK(part_map.part_of_vertex.size() == human_vertices_in_query.rows(),
            "contact: part map '{}' has {} vertices but the human mesh has {}", part_map.version,
            part_map.part_of_vertex.size(), human_vertices_in_query.rows());
  const std::set<int> unique(parts.begin(), parts.end());
  ContactResult r;
  if (unique.empty()) return r;
  std::vector<std::vector<int>> members(body::kNumParts);
  for (Eigen::Index v = 0; v < part_map.part_of_vertex.size(); ++v) {
    const int p = part_map.part_of_vertex[v];
    if (p >= 0 && p < body::kNumParts) members[p].push_back(static_cast<int>(v));
  }
  double total = 0;
  for (int p : unique) {
    HOI_CHECK(p >= 0 && p < body::kNumParts, "contact: part id {} is outside [0, {})", p, body::kNumParts);
    HOI_CHECK(!members[p].empty(), "contact: part {} has no vertices in part map '{}'", p, part_map.version);
    PartDistance d;
    d.part = p;
    d.vertices = static_cast<int>(members[p].size());
    double sum = 0;
    for (int v : members[p]) sum += object_query.Closest(human_vertices_in_query.row(v).transpose()).distance;
    d.mean_m = distance_scale * sum / d.vertices;
    total += d.mean_m;
    r.parts.push_back(d);
  }
  r.raw_m = options.sum_over_parts ? total : total / static_cast<double>(r.parts.size());
  r.value = r.raw_m / size;
  return r;
}

double ApplySquash(double x, Squash squash) {
  switch (squash) {
    case Squash::kNone:
      return x;
    case Squash::kSigmoid:
      return 1.0 / (1.0 + std::exp(-x));
    case Squash::kTwoSigmoidMinusOne:
      return std::tanh(0.5 * x);  // = 2σ(x) − 1, exactly 0 at 0 and accurate near it
  }
  HOI_THROW("unknown squash");
}

Squash ParseSquash(const std::string& name) {
  if (name == "none") return Squash::kNone;
  if (name == "sigmoid") return Squash::kSigmoid;
  if (name == "2sigmoid-1" || name == "2s-1") return Squash::kTwoSigmoidMinusOne;
  HOI_THROW("unknown squash '{}': expected none, sigmoid or 2sigmoid-1", name);
}

std::string SquashName(Squash squash) {
  switch (squash) {
    case Squash::kNone:
      return "none";
    case Squash::kSigmoid:
      return "sigmoid";
    case Squash::kTwoSigmoidMinusOne:
      return "2sigmoid-1";
  }
  return "?";
}

double Co2(double collision, double contact, Squash squash) {
  return ApplySquash(collision, squash) + ApplySquash(contact, squash);
}

ContactClassification ClassifyContacts(const std::vector<std::vector<int>>& predicted,
                                       const std::vector<std::vector<int>>& truth) {
  HOI_CHECK(predicted.size() == truth.size(), "contact classification: {} predicted samples but {} reference samples",
            predicted.size(), truth.size());
  HOI_CHECK(!truth.empty(), "contact classification: no samples");
  ContactClassification c;
  c.samples = static_cast<int>(truth.size());
  double jaccard_sum = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto p = ToBits(predicted[i], "predicted", i);
    const auto g = ToBits(truth[i], "reference", i);
    const long tp = static_cast<long>((p & g).count());
    const long fp = static_cast<long>((p & ~g).count());
    const long fn = static_cast<long>((~p & g).count());
    c.true_positives += tp;
    c.false_positives += fp;
    c.false_negatives += fn;
    c.true_negatives += body::kNumParts - tp - fp - fn;
    const long uni = static_cast<long>((p | g).count());
    jaccard_sum += uni == 0 ? 1.0 : static_cast<double>(tp) / static_cast<double>(uni);
  }
  const long denom = 2 * c.true_positives + c.false_positives + c.false_negatives;
  c.micro_f1 = denom == 0 ? 1.0 : 2.0 * static_cast<double>(c.true_positives) / static_cast<double>(denom);
  c.hamming_loss =
      static_cast<double>(c.false_positives + c.false_negatives) / (static_cast<double>(c.samples) * body::kNumParts);
  c.jaccard = jaccard_sum / c.samples;
  return c;
}

std::vector<bool> GeometricContactVertices(const geometry::Points& human_vertices, const geometry::MeshQuery& object,
                                           double threshold_m) {
  HOI_CHECK(std::isfinite(threshold_m) && threshold_m >= 0, "contact vertices: threshold {} m is not >= 0",
            threshold_m);
  const Eigen::VectorXd d = object.Distances(human_vertices);
  std::vector<bool> out(static_cast<std::size_t>(human_vertices.rows()), false);
  std::vector<Eigen::Index> far;  // only the vertices beyond the threshold need the inside test
  for (Eigen::Index i = 0; i < human_vertices.rows(); ++i) {
    if (d[i] <= threshold_m) {
      out[static_cast<std::size_t>(i)] = true;
    } else {
      far.push_back(i);
    }
  }
  if (!far.empty()) {
    geometry::Points rest(static_cast<Eigen::Index>(far.size()), 3);
    for (std::size_t k = 0; k < far.size(); ++k) rest.row(static_cast<Eigen::Index>(k)) = human_vertices.row(far[k]);
    const Eigen::VectorXd w = object.WindingNumbers(rest);
    for (std::size_t k = 0; k < far.size(); ++k) {
      if (w[static_cast<Eigen::Index>(k)] > 0.5) out[static_cast<std::size_t>(far[k])] = true;
    }
  }
  return out;
}

ContactGeodesicError GeodesicContactError(const geometry::Points& vertices, const geometry::Faces& faces,
                                          const std::vector<bool>& predicted, const std::vector<bool>& truth) {
  const auto n = static_cast<std::size_t>(vertices.rows());
  HOI_CHECK(predicted.size() == n && truth.size() == n,
            "geodesic contact error: {} predicted and {} true labels for a mesh of {} vertices", predicted.size(),
            truth.size(), n);
  // The vertices of a label set; an empty set stands for every vertex (DECO's rule).
  auto members = [n](const std::vector<bool>& labels) {
    std::vector<int> out;
    for (std::size_t i = 0; i < n; ++i)
      if (labels[i]) out.push_back(static_cast<int>(i));
    if (out.empty()) {
      out.resize(n);
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<int>(i);
    }
    return out;
  };
  const std::vector<int> p = members(predicted), g = members(truth);
  ContactGeodesicError e;
  auto mean_distance = [&](const std::vector<int>& from, const std::vector<int>& to) {
    const std::vector<double> d = geometry::FastMarchingDistances(vertices, faces, to);
    double sum = 0;
    int count = 0;
    for (int v : from) {
      const double x = d[static_cast<std::size_t>(v)];
      if (std::isfinite(x)) {
        sum += x;
        ++count;
      } else {
        ++e.unreachable;
      }
    }
    return count ? sum / count : std::numeric_limits<double>::quiet_NaN();
  };
  e.predicted_m = mean_distance(p, g);
  e.missed_m = mean_distance(g, p);
  return e;
}

}  // namespace hoi::metrics
