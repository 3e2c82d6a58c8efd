#include "hoi/metrics/bop.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/json.h"

namespace hoi::metrics {

namespace {

constexpr int kMaxVertices = 20000;      // vertices used for ADD, ADD-S, MSSD, MSPD
constexpr int kDiameterVertices = 2000;  // vertices used for the diameter (pairwise)

geometry::Points EveryKth(const geometry::Points& v, int max_rows) {
  if (v.rows() <= max_rows) return v;
  const int k = static_cast<int>((v.rows() + max_rows - 1) / max_rows);
  geometry::Points out((v.rows() + k - 1) / k, 3);
  for (Eigen::Index i = 0, j = 0; i < v.rows(); i += k, ++j) out.row(j) = v.row(i);
  return out;
}

double AngleDeg(const Eigen::Matrix3d& r) {
  const double c = std::clamp((r.trace() - 1) / 2, -1.0, 1.0);
  // Near 0 the trace form loses precision: use the Frobenius route ‖R − I‖_F = 2√2·sin(θ/2).
  const double f = (r - Eigen::Matrix3d::Identity()).norm();
  if (f < 0.5) return 2 * std::asin(std::min(1.0, f / (2 * std::sqrt(2.0)))) * 180 / M_PI;
  return std::acos(c) * 180 / M_PI;
}

}  // namespace

std::map<std::string, Symmetry> ReadSymmetries(const std::filesystem::path& path) {
  const nlohmann::json doc = ReadJsonFile(path);
  HOI_CHECK(doc.is_object(), "{}: expected an object {{\"<category>\" or \"<category>/<sample>\": symmetry}}",
            path.string());
  const JsonView root(doc, path.string());
  std::map<std::string, Symmetry> out;
  for (const auto& [key, e] : doc.items()) {
    const std::string what = fmt::format("{}: \"{}\"", path.string(), key);
    HOI_CHECK(e.is_object() && (e.contains("axis") || e.contains("rotations")),
              "{}: expected {{\"axis\": [x, y, z]}} (with \"order\" for n-fold) or {{\"rotations\": [3×3, …]}}", what);
    Symmetry s;
    if (e.contains("axis")) {
      const Eigen::Vector3d a = ReadVector<3>(root.At(key).At("axis"));
      HOI_CHECK(a.norm() > 1e-9, "{}: the axis is zero", what);
      const int order = e.value("order", 0);
      HOI_CHECK(order >= 0, "{}: order must be >= 0 (0: continuous)", what);
      if (order == 0) {
        s.axis = a.normalized();
      } else {
        for (int k = 1; k < order; ++k) {
          s.rotations.push_back(Eigen::AngleAxisd(2 * M_PI * k / order, a.normalized()).toRotationMatrix());
        }
      }
    }
    if (e.contains("rotations")) {
      HOI_CHECK(e["rotations"].is_array(), "{}: rotations must be an array of 3×3 matrices", what);
      for (std::size_t i = 0; i < e["rotations"].size(); ++i) {
        const std::string mw = fmt::format("{} rotations[{}]", what, i);
        const Eigen::Matrix3d r = ReadMatrix<3, 3>(root.At(key).At("rotations").At(i));
        HOI_CHECK((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 && r.determinant() > 0,
                  "{}: not a rotation", mw);
        s.rotations.push_back(r);
      }
    }
    out[key] = std::move(s);
  }
  return out;
}

const Symmetry* FindSymmetry(const std::map<std::string, Symmetry>& symmetries, const std::string& sample,
                             const std::string& category) {
  if (auto it = symmetries.find(sample); it != symmetries.end()) return &it->second;
  if (auto it = symmetries.find(category); it != symmetries.end()) return &it->second;
  return nullptr;
}

std::vector<Eigen::Matrix3d> SymmetryRotations(const Symmetry* s, int continuous_steps) {
  std::vector<Eigen::Matrix3d> out = {Eigen::Matrix3d::Identity()};
  if (!s) return out;
  for (const auto& r : s->rotations) out.push_back(r);
  if (s->axis) {
    for (int k = 1; k < continuous_steps; ++k) {
      out.push_back(Eigen::AngleAxisd(2 * M_PI * k / continuous_steps, *s->axis).toRotationMatrix());
    }
  }
  return out;
}

double SymmetricRotationDeg(const Eigen::Matrix3d& pred, const Eigen::Matrix3d& ref, const Symmetry* s) {
  const Eigen::Matrix3d rel = ref.transpose() * pred;  // canonical frame
  if (s && s->axis) {
    const double c = std::clamp(s->axis->dot(rel * *s->axis), -1.0, 1.0);
    return std::acos(c) * 180 / M_PI;
  }
  double best = AngleDeg(rel);
  if (s) {
    // pred·(ref·S)ᵀ has the angle of Sᵀ·rel.
    for (const auto& r : s->rotations) best = std::min(best, AngleDeg(r.transpose() * rel));
  }
  return best;
}

BopEvaluator::BopEvaluator(const geometry::Points& vertices) : vertices_(EveryKth(vertices, kMaxVertices)) {
  HOI_CHECK(vertices_.rows() > 0, "BOP errors: the object has no vertices");
  centroid_ = vertices.colwise().mean().transpose();
  const geometry::Points d = EveryKth(vertices, kDiameterVertices);
  double best = 0;
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < d.rows(); ++j) best = std::max(best, (d.row(i) - d.row(j)).squaredNorm());
  }
  canonical_diameter_ = std::sqrt(best);
  tree_ = std::make_unique<geometry::KdTree>(vertices_);
}

BopEvaluator::~BopEvaluator() = default;

BopErrors BopEvaluator::Evaluate(const geometry::Sim3& pred, const geometry::Sim3& ref, const Symmetry* symmetry,
                                 const std::optional<camera::PinholeCamera>& camera) const {
  HOI_CHECK(pred.IsValid() && ref.IsValid(), "BOP errors: invalid pose");
  BopErrors e;
  e.diameter_cm = std::max(1e-9, 100 * ref.scale * canonical_diameter_);
  if (pred.rotation == ref.rotation && pred.translation == ref.translation && pred.scale == ref.scale) {
    if (camera) e.mspd_px = 0;
    return e;  // a pose against itself: exactly 0, like the other pose errors
  }
  const geometry::Points p = pred.Apply(vertices_);
  const geometry::Points g = ref.Apply(vertices_);
  const Eigen::Index n = vertices_.rows();
  double add = 0, adds = 0;
  const geometry::Sim3 ref_inv = ref.Inverse();
  for (Eigen::Index i = 0; i < n; ++i) {
    add += (p.row(i) - g.row(i)).norm();
    // Nearest posed-reference vertex of P(x): the nearest canonical vertex of G⁻¹P(x), × s_g.
    adds += tree_->Nearest(ref_inv * p.row(i).transpose()).second * ref.scale;
  }
  e.add_cm = 100 * add / n;
  e.adds_cm = 100 * adds / n;
  std::optional<Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>> p_px;
  if (camera) p_px = camera->ProjectPoints(p);
  double mssd = INFINITY, mspd = INFINITY;
  for (const auto& s : SymmetryRotations(symmetry)) {
    geometry::Points q = (vertices_.rowwise() - centroid_.transpose()) * s.transpose();
    q.rowwise() += centroid_.transpose();
    q = ref.Apply(q);
    mssd = std::min(mssd, (p - q).rowwise().norm().maxCoeff());
    if (p_px) mspd = std::min(mspd, (*p_px - camera->ProjectPoints(q)).rowwise().norm().maxCoeff());
  }
  e.mssd_cm = 100 * mssd;
  if (p_px) e.mspd_px = mspd;
  e.rotation_sym_deg = SymmetricRotationDeg(pred.rotation, ref.rotation, symmetry);
  return e;
}

const std::vector<double>& MssdThresholds() {
  static const std::vector<double> t = {0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45, 0.50};
  return t;
}
const std::vector<double>& MspdThresholds() {
  static const std::vector<double> t = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  return t;
}

}  // namespace hoi::metrics
