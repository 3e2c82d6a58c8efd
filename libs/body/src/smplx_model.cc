#include "hoi/body/smplx_model.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "blocked_gemv.h"
#include "hoi/core/error.h"
#include "hoi/core/npz.h"

namespace hoi::body {

namespace fs = std::filesystem;
using internal::BlockedMatrix;

const std::vector<std::string>& JointNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {
        "pelvis",       "left_hip",    "right_hip",       "spine1",          "left_knee",  "right_knee",  "spine2",
        "left_ankle",   "right_ankle", "spine3",          "left_foot",       "right_foot", "neck",        "left_collar",
        "right_collar", "head",        "left_shoulder",   "right_shoulder",  "left_elbow", "right_elbow", "left_wrist",
        "right_wrist",  "jaw",         "left_eye_smplhf", "right_eye_smplhf"};
    for (const char* side : {"left", "right"}) {
      for (const char* finger : {"index", "middle", "pinky", "ring", "thumb"}) {
        for (int i = 1; i <= 3; ++i) n.push_back(fmt::format("{}_{}{}", side, finger, i));
      }
    }
    return n;
  }();
  return names;
}

const std::vector<int>& SmplxParents() {
  static const std::vector<int> parents = [] {
    std::vector<int> p = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15};
    for (int wrist : {20, 21}) {
      for (int f = 0; f < 5; ++f) {
        const int first = static_cast<int>(p.size());
        p.push_back(wrist);
        p.push_back(first);
        p.push_back(first + 1);
      }
    }
    return p;
  }();
  return parents;
}

struct SmplxModel::Data {
  fs::path path;
  int num_vertices = 0;
  Points v_template;  // float32-rounded, #V×3
  Faces faces;
  std::vector<int> parents;
  Eigen::MatrixXd weights;      // #V×55, float32-rounded
  Eigen::MatrixXd j_regressor;  // 55×#V, float32-rounded
  int num_shape = 0, num_expr = 0, expr_start = 0;
  BlockedMatrix shape_dirs;                // 3V × num_shape
  BlockedMatrix expr_dirs;                 // 3V × num_expr
  internal::GroupSparseBlocked pose_dirs;  // 3V × 486, zero 9-column joint groups skipped
  int padded_rows = 0;
  // Joints without the mesh: J = j_template + j_shape·betas + j_expr·expr.
  Eigen::Matrix<double, kNumJoints * 3, 1> j_template;
  Eigen::MatrixXd j_shape;  // 165 × num_shape
  Eigen::MatrixXd j_expr;   // 165 × num_expr
  // Sparse skinning weights (CSR over vertices).
  std::vector<int> skin_begin;
  std::vector<int> skin_joint;
  std::vector<double> skin_weight;
  Eigen::Matrix<double, 45, 45, Eigen::RowMajor> hands_components[2];  // rows are components
  Eigen::Matrix<double, 45, 1> hands_mean[2];
  std::vector<Eigen::Vector3i> lmk_faces;
  std::vector<Eigen::Vector3d> lmk_bary;
  std::string fingerprint;
};

namespace {

double RoundToFloat(double v) { return static_cast<double>(static_cast<float>(v)); }

std::vector<double> Doubles(const NpzFile& npz, const std::string& key, const std::vector<std::int64_t>& shape) {
  const NpyArray& a = npz.Get(key, shape);
  HOI_CHECK(a.type != NpyType::kBool, "{}: key '{}' is boolean, expected numbers", npz.Path().string(), key);
  std::vector<double> v = a.ToDoubles();
  for (double x : v) {
    if (!std::isfinite(x)) HOI_THROW("{}: key '{}' holds a non-finite value", npz.Path().string(), key);
  }
  return v;
}

std::vector<std::int64_t> Ints(const NpzFile& npz, const std::string& key, const std::vector<std::int64_t>& shape) {
  const NpyArray& a = npz.Get(key, shape);
  HOI_CHECK(a.IsInteger(), "{}: key '{}' has dtype {}, expected integers", npz.Path().string(), key, NpyDescr(a.type));
  return a.ToInt64s();
}

std::string Hex64(std::uint64_t h) { return fmt::format("{:016x}", h); }

std::uint64_t Fnv(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 1099511628211ull;
  }
  return h;
}

// Rodrigues formula, exact near 0 (Taylor) and accurate to π.
Eigen::Matrix3d Rodrigues(const Eigen::Vector3d& v) {
  const double t2 = v.squaredNorm();
  Eigen::Matrix3d k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  double a, b;  // R = I + a·K + b·K², K = [v]×
  if (t2 < 1e-12) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  return Eigen::Matrix3d::Identity() + a * k + b * (k * k);
}

void CheckFinite(const Eigen::Ref<const Eigen::VectorXd>& v, const char* name) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) HOI_THROW("SMPL-X parameters: '{}'[{}] is not finite ({})", name, i, v[i]);
  }
}

}  // namespace

SmplxModel SmplxModel::Load(const fs::path& npz_path) { return FromNpz(NpzFile::Read(npz_path)); }

SmplxModel SmplxModel::FromNpz(const NpzFile& npz) {
  const std::string file = npz.Path().string();
  auto d = std::make_shared<Data>();
  d->path = npz.Path();

  const NpyArray& vt = npz.Get("v_template", {-1, 3});
  const int nv = static_cast<int>(vt.shape[0]);
  HOI_CHECK(nv > 0, "{}: key 'v_template' has no vertices", file);
  d->num_vertices = nv;
  {
    const std::vector<double> v = Doubles(npz, "v_template", {nv, 3});
    d->v_template.resize(nv, 3);
    for (int i = 0; i < nv * 3; ++i) d->v_template.data()[i] = RoundToFloat(v[i]);
  }
  {
    const std::vector<std::int64_t> f = Ints(npz, "f", {-1, 3});
    const int nf = static_cast<int>(f.size() / 3);
    d->faces.resize(nf, 3);
    for (int i = 0; i < nf * 3; ++i) {
      if (f[i] < 0 || f[i] >= nv) HOI_THROW("{}: key 'f' has vertex index {} outside [0, {})", file, f[i], nv);
      d->faces.data()[i] = static_cast<int>(f[i]);
    }
  }
  {
    const std::vector<std::int64_t> kt = Ints(npz, "kintree_table", {2, kNumJoints});
    d->parents.resize(kNumJoints);
    d->parents[0] = -1;
    for (int j = 1; j < kNumJoints; ++j) {
      const std::int64_t p = kt[j];
      if (p < 0 || p >= j) {
        HOI_THROW("{}: key 'kintree_table' gives joint {} the parent {}; parents must precede their children", file, j,
                  p);
      }
      d->parents[j] = static_cast<int>(p);
    }
  }
  {
    const std::vector<double> w = Doubles(npz, "weights", {nv, kNumJoints});
    d->weights.resize(nv, kNumJoints);
    d->skin_begin.assign(1, 0);
    for (int v = 0; v < nv; ++v) {
      for (int j = 0; j < kNumJoints; ++j) {
        const double x = RoundToFloat(w[static_cast<std::size_t>(v) * kNumJoints + j]);
        d->weights(v, j) = x;
        if (x != 0.0) {
          d->skin_joint.push_back(j);
          d->skin_weight.push_back(x);
        }
      }
      d->skin_begin.push_back(static_cast<int>(d->skin_joint.size()));
    }
  }
  {
    const std::vector<double> r = Doubles(npz, "J_regressor", {kNumJoints, nv});
    d->j_regressor.resize(kNumJoints, nv);
    for (int j = 0; j < kNumJoints; ++j) {
      for (int v = 0; v < nv; ++v) d->j_regressor(j, v) = RoundToFloat(r[static_cast<std::size_t>(j) * nv + v]);
    }
  }
  // Shape and expression directions: 300 + 100 (v1.1 layout) when >= 400 columns, else 10 + rest.
  const NpyArray& sd_array = npz.Get("shapedirs", {nv, 3, -1});
  const int total_cols = static_cast<int>(sd_array.shape[2]);
  if (total_cols >= 400) {
    d->num_shape = 300;
    d->expr_start = 300;
    d->num_expr = total_cols - 300;
  } else {
    d->num_shape = std::min(total_cols, 10);
    d->expr_start = 10;
    d->num_expr = std::clamp(total_cols - 10, 0, 10);
  }
  {
    auto blocked = [&](const std::string& key, const NpyArray& a, int total, int start, int count, BlockedMatrix* out) {
      HOI_CHECK(a.IsFloat(), "{}: key '{}' has dtype {}, expected float32 or float64", file, key, NpyDescr(a.type));
      if (!BlockedMatrix::FromColumns(a.data.data(), a.type == NpyType::kFloat32, 3 * nv, total, start, count, out)) {
        HOI_THROW("{}: key '{}' holds a non-finite value", file, key);
      }
    };
    blocked("shapedirs", sd_array, total_cols, 0, d->num_shape, &d->shape_dirs);
    blocked("shapedirs", sd_array, total_cols, d->expr_start, d->num_expr, &d->expr_dirs);
    const int pose_cols = (kNumJoints - 1) * 9;
    const NpyArray& pd = npz.Get("posedirs", {nv, 3, pose_cols});
    BlockedMatrix dense;
    blocked("posedirs", pd, pose_cols, 0, pose_cols, &dense);
    d->padded_rows = dense.PaddedRows();
    d->pose_dirs = internal::GroupSparseBlocked(dense, 9);
  }
  // Joint regression of the template and of each blend-shape column (float-rounded data).
  {
    d->j_shape.setZero(kNumJoints * 3, d->num_shape);
    d->j_expr.setZero(kNumJoints * 3, d->num_expr);
    d->j_template.setZero();
    for (int j = 0; j < kNumJoints; ++j) {
      for (int v = 0; v < nv; ++v) {
        const double w = d->j_regressor(j, v);
        if (w == 0.0) continue;
        for (int c = 0; c < 3; ++c) {
          const int r = 3 * v + c;
          d->j_template[3 * j + c] += w * d->v_template(v, c);
          for (int k = 0; k < d->num_shape; ++k) d->j_shape(3 * j + c, k) += w * d->shape_dirs.At(r, k);
          for (int k = 0; k < d->num_expr; ++k) d->j_expr(3 * j + c, k) += w * d->expr_dirs.At(r, k);
        }
      }
    }
  }
  for (int side = 0; side < 2; ++side) {
    const std::string s = side == 0 ? "l" : "r";
    const std::vector<double> comp = Doubles(npz, "hands_components" + s, {45, 45});
    const std::vector<double> mean = Doubles(npz, "hands_mean" + s, {45});
    for (int i = 0; i < 45 * 45; ++i) d->hands_components[side].data()[i] = comp[i];
    for (int i = 0; i < 45; ++i) d->hands_mean[side][i] = mean[i];
  }
  if (npz.Has("lmk_faces_idx") || npz.Has("lmk_bary_coords")) {
    const std::vector<std::int64_t> lf = Ints(npz, "lmk_faces_idx", {-1});
    const std::vector<double> lb = Doubles(npz, "lmk_bary_coords", {static_cast<std::int64_t>(lf.size()), 3});
    for (std::size_t i = 0; i < lf.size(); ++i) {
      if (lf[i] < 0 || lf[i] >= d->faces.rows()) {
        HOI_THROW("{}: key 'lmk_faces_idx' has face index {} outside [0, {})", file, lf[i], d->faces.rows());
      }
      d->lmk_faces.push_back(d->faces.row(lf[i]).transpose());
      d->lmk_bary.emplace_back(lb[3 * i], lb[3 * i + 1], lb[3 * i + 2]);
    }
  }
  std::uint64_t h = 1469598103934665603ull;
  h = Fnv(h, d->v_template.data(), sizeof(double) * d->v_template.size());
  h = Fnv(h, d->faces.data(), sizeof(int) * d->faces.size());
  h = Fnv(h, d->weights.data(), sizeof(double) * d->weights.size());
  d->fingerprint = Hex64(h);

  SmplxModel m;
  m.data_ = std::move(d);
  return m;
}

int SmplxModel::NumVertices() const { return data_->num_vertices; }
int SmplxModel::NumShapeColumns() const { return data_->num_shape; }
int SmplxModel::NumExpressionColumns() const { return data_->num_expr; }
const Faces& SmplxModel::FaceIndices() const { return data_->faces; }
const Points& SmplxModel::Template() const { return data_->v_template; }
const std::vector<int>& SmplxModel::Parents() const { return data_->parents; }
const Eigen::MatrixXd& SmplxModel::SkinningWeights() const { return data_->weights; }
const Eigen::MatrixXd& SmplxModel::JointRegressor() const { return data_->j_regressor; }
int SmplxModel::NumLandmarks() const { return static_cast<int>(data_->lmk_faces.size()); }
const fs::path& SmplxModel::SourcePath() const { return data_->path; }
std::string SmplxModel::Fingerprint() const { return data_->fingerprint; }

Points SmplxModel::RestJoints() const {
  Points j(kNumJoints, 3);
  for (int i = 0; i < kNumJoints; ++i) j.row(i) = data_->j_template.segment<3>(3 * i).transpose();
  return j;
}

SmplxOutput SmplxModel::Forward(const SmplxParams& p, const ForwardOptions& options) const {
  const Data& d = *data_;
  // --- validate
  HOI_CHECK(p.body_pose.size() == 63, "SMPL-X parameters: 'body_pose' has {} values, expected 63", p.body_pose.size());
  if (options.use_pca) {
    HOI_CHECK(p.lhand_pose.size() >= 1 && p.lhand_pose.size() <= 45,
              "SMPL-X parameters: 'lhand_pose' has {} PCA coefficients, expected 1..45", p.lhand_pose.size());
    HOI_CHECK(p.rhand_pose.size() == p.lhand_pose.size(),
              "SMPL-X parameters: 'rhand_pose' has {} PCA coefficients, 'lhand_pose' {}", p.rhand_pose.size(),
              p.lhand_pose.size());
  } else {
    HOI_CHECK(p.lhand_pose.size() == 45, "SMPL-X parameters: 'lhand_pose' has {} values, expected 45 (axis-angle)",
              p.lhand_pose.size());
    HOI_CHECK(p.rhand_pose.size() == 45, "SMPL-X parameters: 'rhand_pose' has {} values, expected 45 (axis-angle)",
              p.rhand_pose.size());
  }
  HOI_CHECK(p.betas.size() <= d.num_shape, "SMPL-X parameters: 'betas' has {} values, the model {} shape columns",
            p.betas.size(), d.num_shape);
  HOI_CHECK(p.expression.size() <= d.num_expr,
            "SMPL-X parameters: 'expression' has {} values, the model {} expression columns", p.expression.size(),
            d.num_expr);
  CheckFinite(p.root_pose, "root_pose");
  CheckFinite(p.body_pose, "body_pose");
  CheckFinite(p.jaw_pose, "jaw_pose");
  CheckFinite(p.leye_pose, "leye_pose");
  CheckFinite(p.reye_pose, "reye_pose");
  CheckFinite(p.lhand_pose, "lhand_pose");
  CheckFinite(p.rhand_pose, "rhand_pose");
  CheckFinite(p.betas, "betas");
  CheckFinite(p.expression, "expression");
  CheckFinite(p.transl, "transl");

  SmplxOutput out;
  // --- full pose
  out.full_pose.row(0) = p.root_pose.transpose();
  for (int j = 0; j < kNumBodyJoints; ++j) out.full_pose.row(1 + j) = p.body_pose.segment<3>(3 * j).transpose();
  out.full_pose.row(22) = p.jaw_pose.transpose();
  out.full_pose.row(23) = p.leye_pose.transpose();
  out.full_pose.row(24) = p.reye_pose.transpose();
  for (int side = 0; side < 2; ++side) {
    const Eigen::VectorXd& in = side == 0 ? p.lhand_pose : p.rhand_pose;
    Eigen::Matrix<double, 45, 1> hand;
    if (options.use_pca) {
      const int n = static_cast<int>(in.size());
      hand = d.hands_components[side].topRows(n).transpose() * in;
    } else {
      hand = in;
    }
    if (!options.flat_hand_mean) hand += d.hands_mean[side];
    for (int j = 0; j < kNumHandJoints; ++j) out.full_pose.row(25 + 15 * side + j) = hand.segment<3>(3 * j).transpose();
  }

  // --- joints of the shaped rest mesh
  Eigen::Matrix<double, kNumJoints * 3, 1> jflat = d.j_template;
  const int nb = static_cast<int>(p.betas.size()), ne = static_cast<int>(p.expression.size());
  if (nb > 0) jflat.noalias() += d.j_shape.leftCols(nb) * p.betas;
  if (ne > 0) jflat.noalias() += d.j_expr.leftCols(ne) * p.expression;

  // --- rotations, pose feature, kinematic chain
  std::array<Eigen::Matrix3d, kNumJoints> rot;
  float pose_feature[(kNumJoints - 1) * 9];
  for (int j = 0; j < kNumJoints; ++j) {
    rot[j] = Rodrigues(out.full_pose.row(j).transpose());
    if (j > 0) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          pose_feature[9 * (j - 1) + 3 * r + c] = static_cast<float>(rot[j](r, c) - (r == c ? 1.0 : 0.0));
        }
      }
    }
  }
  std::array<Eigen::Matrix3d, kNumJoints> g_rot;
  std::array<Eigen::Vector3d, kNumJoints> g_t;
  out.joints.resize(kNumJoints, 3);
  out.joint_transforms.resize(kNumJoints);
  struct Affine {
    double m[12];  // row-major 3×4
  };
  std::array<Affine, kNumJoints> a;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3d jj = jflat.segment<3>(3 * j);
    if (j == 0) {
      g_rot[0] = rot[0];
      g_t[0] = jj;
    } else {
      const int par = d.parents[j];
      const Eigen::Vector3d rel = jj - jflat.segment<3>(3 * par);
      g_rot[j] = g_rot[par] * rot[j];
      g_t[j] = g_rot[par] * rel + g_t[par];
    }
    out.joints.row(j) = (g_t[j] + p.transl).transpose();
    const Eigen::Vector3d t = g_t[j] - g_rot[j] * jj;
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = g_rot[j];
    m.topRightCorner<3, 1>() = t + p.transl;
    out.joint_transforms[j] = m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a[j].m[4 * r + c] = g_rot[j](r, c);
      a[j].m[4 * r + 3] = t[r];
    }
  }

  // --- blend shapes: v = template + S·betas + E·expr (+ P·pose_feature)
  const int nv = d.num_vertices;
  thread_local std::vector<double> v;
  v.assign(static_cast<std::size_t>(d.padded_rows), 0.0);  // 3·#V rounded up to 32
  std::copy(d.v_template.data(), d.v_template.data() + 3 * nv, v.begin());
  thread_local std::vector<float> coeffs;
  coeffs.resize(static_cast<std::size_t>(std::max(nb, ne)) + 1);
  if (nb > 0) {
    for (int k = 0; k < nb; ++k) coeffs[k] = static_cast<float>(p.betas[k]);
    d.shape_dirs.MultiplyAdd(0, nb, coeffs.data(), v.data());
  }
  if (ne > 0) {
    for (int k = 0; k < ne; ++k) coeffs[k] = static_cast<float>(p.expression[k]);
    d.expr_dirs.MultiplyAdd(0, ne, coeffs.data(), v.data());
  }
  if (options.pose_blend_shapes) d.pose_dirs.MultiplyAdd(pose_feature, v.data());
  if (options.keep_rest) {
    out.rest_vertices.resize(nv, 3);
    std::copy(v.begin(), v.begin() + 3 * nv, out.rest_vertices.data());
    out.rest_joints.resize(kNumJoints, 3);
    for (int j = 0; j < kNumJoints; ++j) out.rest_joints.row(j) = jflat.segment<3>(3 * j).transpose();
  }

  // --- skinning
  out.vertices.resize(nv, 3);
  double* dst = out.vertices.data();
  const double tx = p.transl.x(), ty = p.transl.y(), tz = p.transl.z();
  for (int i = 0; i < nv; ++i) {
    double t[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int e = d.skin_begin[i]; e < d.skin_begin[i + 1]; ++e) {
      const double w = d.skin_weight[e];
      const double* m = a[d.skin_joint[e]].m;
      for (int q = 0; q < 12; ++q) t[q] += w * m[q];
    }
    const double x = v[3 * i], y = v[3 * i + 1], z = v[3 * i + 2];
    dst[3 * i] = t[0] * x + t[1] * y + t[2] * z + t[3] + tx;
    dst[3 * i + 1] = t[4] * x + t[5] * y + t[6] * z + t[7] + ty;
    dst[3 * i + 2] = t[8] * x + t[9] * y + t[10] * z + t[11] + tz;
  }

  // --- landmarks
  out.landmarks.resize(static_cast<Eigen::Index>(d.lmk_faces.size()), 3);
  for (std::size_t l = 0; l < d.lmk_faces.size(); ++l) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) s += d.lmk_bary[l][c] * out.vertices.row(d.lmk_faces[l][c]).transpose();
    out.landmarks.row(static_cast<Eigen::Index>(l)) = s.transpose();
  }
  return out;
}

mesh::TriangleMesh SmplxModel::PosedMesh(const SmplxParams& params, const ForwardOptions& options) const {
  mesh::TriangleMesh m;
  m.vertices = Forward(params, options).vertices;
  m.faces = data_->faces;
  return m;
}

Eigen::VectorXd SmplxModel::PoseBlendTranspose(const Points& g_rest, int joints_below) const {
  const Data& d = *data_;
  HOI_CHECK(g_rest.rows() == d.num_vertices && g_rest.cols() == 3,
            "PoseBlendTranspose: gradient has {} rows, the model {} vertices", g_rest.rows(), d.num_vertices);
  std::vector<double> in(static_cast<std::size_t>(d.padded_rows), 0.0);
  std::copy(g_rest.data(), g_rest.data() + 3 * d.num_vertices, in.begin());
  Eigen::VectorXd out = Eigen::VectorXd::Zero((kNumJoints - 1) * 9);
  d.pose_dirs.TransposeMultiplyAdd(in.data(), out.data(), std::max(0, joints_below - 1));
  return out;
}

}  // namespace hoi::body
