#include "hoi/body/mannequin.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "hoi/body/smplx_model.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/core/npz.h"
#include "hoi/core/temp_dir.h"
#include "mannequin_cache.h"

namespace fs = std::filesystem;

namespace hoi::body {
namespace {

const fs::path& MannequinPath() {
  static const fs::path p = testing::CachedMannequinPath();
  return p;
}

const SmplxModel& Mannequin() {
  static const SmplxModel m = SmplxModel::Load(MannequinPath());
  return m;
}

TEST(Mannequin, IsDeterministic) {
  const ScopedTempDir tmp("hoi_mannequin_again");
  const fs::path other = tmp / "again.npz";
  WriteMannequinModel(other);
  EXPECT_EQ(ReadFileToString(MannequinPath()), ReadFileToString(other));
}

TEST(Mannequin, HasTheRealKeyLayout) {
  const NpzFile npz = NpzFile::Read(MannequinPath());
  const std::int64_t nv = Mannequin().NumVertices();
  EXPECT_EQ(npz.Get("shapedirs", {nv, 3, 400}).NumElements(), nv * 1200);
  EXPECT_EQ(npz.Get("posedirs", {nv, 3, 486}).NumElements(), nv * 3 * 486);
  EXPECT_EQ(npz.Get("J_regressor", {55, nv}).NumElements(), nv * 55);
  EXPECT_EQ(npz.Get("kintree_table", {2, 55}).ToInt64s()[0], 4294967295LL);
  for (const char* k : {"hands_meanl", "hands_meanr", "lmk_faces_idx", "lmk_bary_coords", "dynamic_lmk_faces_idx",
                        "dynamic_lmk_bary_coords", "vt", "ft", "f", "hands_coeffsl", "hands_coeffsr", "allow_pickle"}) {
    EXPECT_TRUE(npz.Has(k)) << k;
  }
  EXPECT_EQ(Mannequin().Parents(), SmplxParents());
  EXPECT_EQ(Mannequin().NumShapeColumns(), 300);
  EXPECT_EQ(Mannequin().NumExpressionColumns(), 100);
  EXPECT_EQ(Mannequin().NumLandmarks(), 51);
  // Hand PCA rows are orthonormal.
  const std::vector<double> c = npz.Get("hands_componentsl", {45, 45}).ToDoubles();
  const Eigen::Map<const Eigen::Matrix<double, 45, 45, Eigen::RowMajor>> m(c.data());
  EXPECT_LT((m * m.transpose() - Eigen::Matrix<double, 45, 45>::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Mannequin, IsAClosedOutwardHumanSizedSurface) {
  const SmplxModel& m = Mannequin();
  const int nv = m.NumVertices();
  EXPECT_GT(nv, 2000);
  EXPECT_LT(nv, 9000);
  const Points& v = m.Template();
  const double height = v.col(1).maxCoeff() - v.col(1).minCoeff();
  EXPECT_NEAR(height, 1.72, 0.005);
  const double span = v.col(0).maxCoeff() - v.col(0).minCoeff();
  EXPECT_GT(span, 1.5);  // T-pose arm span
  EXPECT_LT(span, 1.9);
  // Every directed edge appears once and its reverse once: closed and consistently oriented.
  std::map<std::pair<int, int>, int> directed;
  const Faces& f = m.FaceIndices();
  for (int i = 0; i < f.rows(); ++i) {
    for (int c = 0; c < 3; ++c) ++directed[{f(i, c), f(i, (c + 1) % 3)}];
  }
  int bad = 0;
  for (const auto& [e, n] : directed) {
    if (n != 1 || directed.count({e.second, e.first}) == 0 || directed.at({e.second, e.first}) != 1) ++bad;
  }
  EXPECT_EQ(bad, 0);
  // Signed volume positive (outward normals), of a plausible body volume (m³).
  double vol = 0;
  for (int i = 0; i < f.rows(); ++i) {
    vol += v.row(f(i, 0)).dot(v.row(f(i, 1)).cross(v.row(f(i, 2)))) / 6.0;
  }
  EXPECT_GT(vol, 0.04);
  EXPECT_LT(vol, 0.12);
  // One connected piece.
  std::vector<int> comp(nv);
  for (int i = 0; i < nv; ++i) comp[i] = i;
  std::function<int(int)> find = [&](int x) { return comp[x] == x ? x : comp[x] = find(comp[x]); };
  for (int i = 0; i < f.rows(); ++i) {
    comp[find(f(i, 0))] = find(f(i, 1));
    comp[find(f(i, 1))] = find(f(i, 2));
  }
  std::set<int> roots;
  for (int i = 0; i < nv; ++i) roots.insert(find(i));
  EXPECT_EQ(roots.size(), 1u);
}

TEST(Mannequin, RigIsConsistent) {
  const SmplxModel& m = Mannequin();
  const Eigen::VectorXd wsum = m.SkinningWeights().rowwise().sum();
  EXPECT_LT((wsum.array() - 1.0).abs().maxCoeff(), 1e-6);
  EXPECT_GE(m.SkinningWeights().minCoeff(), 0.0);
  const Eigen::VectorXd rsum = m.JointRegressor().rowwise().sum();
  EXPECT_LT((rsum.array() - 1.0).abs().maxCoeff(), 1e-6);
  const Points j = m.RestJoints();
  // Left is +x, the head is above the pelvis, the left wrist far out on +x.
  EXPECT_GT(j(1, 0), 0.05);
  EXPECT_LT(j(2, 0), -0.05);
  EXPECT_GT(j(15, 1) - j(0, 1), 0.5);
  EXPECT_GT(j(20, 0), 0.6);
  EXPECT_GT(j(23, 2), j(15, 2));  // eyes in front of the head joint
}

TEST(Mannequin, PosesLikeABody) {
  const SmplxModel& m = Mannequin();
  SmplxParams p;
  const SmplxOutput rest = m.Forward(p);
  p.body_pose.segment<3>(3 * (18 - 1)) = Eigen::Vector3d(0, -1.5, 0);  // left elbow bends
  const SmplxOutput bent = m.Forward(p);
  const Eigen::VectorXd moved = (bent.vertices - rest.vertices).rowwise().norm();
  const Eigen::MatrixXd& w = m.SkinningWeights();
  double max_hand = 0, max_right = 0;
  for (int i = 0; i < m.NumVertices(); ++i) {
    int dom = 0;
    w.row(i).maxCoeff(&dom);
    if (dom == 20 || (dom >= 25 && dom < 40)) max_hand = std::max(max_hand, moved[i]);  // left hand
    if (w(i, 21) > 0.5 || w(i, 8) > 0.5) max_right = std::max(max_right, moved[i]);
  }
  EXPECT_GT(max_hand, 0.2);
  EXPECT_EQ(max_right, 0.0);
  // The left wrist moved by the forearm length rotated about y, staying ~at the elbow's distance.
  const double forearm = (rest.joints.row(20) - rest.joints.row(18)).norm();
  EXPECT_NEAR((bent.joints.row(20) - bent.joints.row(18)).norm(), forearm, 1e-9);
  // Shape: the first beta makes the body taller.
  SmplxParams tall;
  tall.betas[0] = 2.0;
  const Points tv = m.Forward(tall).vertices;
  EXPECT_GT(tv.col(1).maxCoeff() - tv.col(1).minCoeff(), 1.72 * 1.05);
  // Expression 0 opens the mouth: some face vertex moves down by millimetres.
  SmplxParams expr;
  expr.expression[0] = 2.0;
  const double drop = (rest.vertices.col(1) - m.Forward(expr).vertices.col(1)).maxCoeff();
  EXPECT_GT(drop, 0.01);
}

}  // namespace
}  // namespace hoi::body
