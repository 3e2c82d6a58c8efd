#include "hoi/body/part_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <set>

#include "hoi/body/mannequin.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/ids.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/temp_dirs.h"
#include "hoi/testing/test_data.h"
#include "mannequin_cache.h"

namespace fs = std::filesystem;

namespace hoi::body {
namespace {

const SmplxModel& MannequinModel() {
  static const SmplxModel m = SmplxModel::Load(testing::CachedMannequinPath());
  return m;
}

fs::path SyntheticPath() { return hoi::testing::TestData("smplx") / "model_stored.npz"; }

// Number of connected pieces of a vertex set over mesh edges.
int Pieces(const std::vector<int>& verts, const Faces& faces, int nv) {
  std::vector<int> parent(nv);
  for (int i = 0; i < nv; ++i) parent[i] = i;
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  std::vector<bool> in(nv, false);
  for (int v : verts) in[v] = true;
  for (int f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c), b = faces(f, (c + 1) % 3);
      if (in[a] && in[b]) parent[find(a)] = find(b);
    }
  }
  std::set<int> roots;
  for (int v : verts) roots.insert(find(v));
  return static_cast<int>(roots.size());
}

// Joint (or midpoint of two joints) each part should sit near.
Eigen::Vector3d Anchor(int part, const Points& j) {
  auto J = [&](int i) -> Eigen::Vector3d { return j.row(i).transpose(); };
  auto mid = [&](int a, int b) -> Eigen::Vector3d { return 0.5 * (J(a) + J(b)); };
  const std::string& n = PartNames()[part];
  const bool l = n.rfind("left_", 0) == 0;
  const int s = l ? 0 : 1;
  if (n == "bottom") return J(0);
  if (n == "back" || n == "torso") return J(6);
  if (n == "neck") return J(12);
  if (n == "head" || n == "nose" || n.find("ear") != std::string::npos) return J(15);
  if (n == "jaw" || n == "mouth") return J(22);
  if (n.find("eye") != std::string::npos) return J(23 + s);
  if (n.find("shoulder") != std::string::npos) return mid(13 + s, 16 + s);
  if (n.find("upper_arm") != std::string::npos) return mid(16 + s, 18 + s);
  if (n.find("elbow") != std::string::npos) return J(18 + s);
  if (n.find("lower_arm") != std::string::npos) return mid(18 + s, 20 + s);
  if (n.find("palm") != std::string::npos) return J(20 + s);
  if (n.find("fingers") != std::string::npos) return J(l ? 29 : 44);  // middle2
  if (n.find("hip") != std::string::npos) return J(1 + s);
  if (n.find("upper_leg") != std::string::npos) return mid(1 + s, 4 + s);
  if (n.find("knee") != std::string::npos) return J(4 + s);
  if (n.find("lower_leg") != std::string::npos) return mid(4 + s, 7 + s);
  return mid(7 + s, 10 + s);  // foot
}

void CheckMap(const SmplxModel& model, const PartMap& map, const std::set<std::string>& may_be_empty, double near_m) {
  ASSERT_EQ(map.part_of_vertex.size(), model.NumVertices());
  EXPECT_GE(map.part_of_vertex.minCoeff(), 0);
  EXPECT_LT(map.part_of_vertex.maxCoeff(), kNumParts);
  const auto lists = map.VerticesOfParts();
  const Points joints = model.RestJoints();
  for (int p = 0; p < kNumParts; ++p) {
    const std::string& name = PartNames()[p];
    if (lists[p].empty()) {
      EXPECT_TRUE(may_be_empty.count(name)) << name << " is empty";
      continue;
    }
    EXPECT_EQ(Pieces(lists[p], model.FaceIndices(), model.NumVertices()), 1) << name;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : lists[p]) c += model.Template().row(v).transpose();
    c /= static_cast<double>(lists[p].size());
    EXPECT_LT((c - Anchor(p, joints)).norm(), near_m) << name;
    // Sides follow the model's +x = left.
    if (name.rfind("left_", 0) == 0) {
      EXPECT_GT(c.x(), 0.0) << name;
    }
    if (name.rfind("right_", 0) == 0) {
      EXPECT_LT(c.x(), 0.0) << name;
    }
  }
}

TEST(PartNames, FollowTheDesignOrderAndResourceFile) {
  ASSERT_EQ(PartNames().size(), static_cast<std::size_t>(kNumParts));
  EXPECT_EQ(PartNames()[0], "bottom");
  EXPECT_EQ(PartNames()[7], "mouth");
  EXPECT_EQ(PartNames()[8], "left_eye");
  EXPECT_EQ(PartNames()[15], "right_upper_arm");
  EXPECT_EQ(PartNames()[33], "right_foot");
  EXPECT_EQ(PartId("left_knee"), 28);
  EXPECT_EQ(PartId("elbow"), -1);
  const nlohmann::json res = ReadJsonFile(fs::path(HOI_SOURCE_DIR) / "resources" / "body_parts.json");
  ASSERT_EQ(res["parts"].size(), static_cast<std::size_t>(kNumParts));
  for (int p = 0; p < kNumParts; ++p) {
    EXPECT_EQ(res["parts"][p]["id"].get<int>(), p);
    EXPECT_EQ(res["parts"][p]["name"].get<std::string>(), PartNames()[p]);
    EXPECT_EQ(res["parts"][p]["color"].size(), 3u);
  }
}

TEST(PartMap, MannequinPartsAreNonEmptyConnectedAndInPlace) {
  const PartMap map = BuildPartMap(MannequinModel());
  CheckMap(MannequinModel(), map, {}, 0.15);
  EXPECT_EQ(map.version, "hoikit-partmap/1:" + MannequinModel().Fingerprint());
}

// Adjacency over the mannequin's edges: symmetric, never the part itself, and the chain of the
// arm (lower arm – palm – fingers) as the body has it; a palm never touches a foot.
TEST(PartMap, NeighboursFollowTheMeshEdges) {
  const SmplxModel& model = MannequinModel();
  const PartMap map = BuildPartMap(model);
  const auto nb = PartNeighbours(map, model.FaceIndices());
  ASSERT_EQ(nb.size(), static_cast<std::size_t>(kNumParts));
  auto has = [&](const char* a, const char* b) {
    const auto& l = nb[PartId(a)];
    return std::find(l.begin(), l.end(), PartId(b)) != l.end();
  };
  for (int p = 0; p < kNumParts; ++p)
    for (const int q : nb[p]) {
      EXPECT_NE(p, q);
      EXPECT_TRUE(std::find(nb[q].begin(), nb[q].end(), p) != nb[q].end()) << p << " " << q;
    }
  EXPECT_TRUE(has("left_palm", "left_fingers"));
  EXPECT_TRUE(has("left_palm", "left_lower_arm"));
  EXPECT_FALSE(has("left_palm", "left_foot"));
  EXPECT_FALSE(has("left_palm", "right_palm"));
  Faces bad(1, 3);
  bad << 0, 1, model.NumVertices();
  EXPECT_THROW(PartNeighbours(map, bad), Error);
}

TEST(PartMap, SyntheticModelPartsAreConnectedAndInPlace) {
  HOI_SKIP_WITHOUT_TEST_DATA(SyntheticPath());
  const SmplxModel model = SmplxModel::Load(SyntheticPath());
  const PartMap map = BuildPartMap(model);
  // 280 vertices, 4-vertex rings per joint: the face has too few vertices for every face
  // region, so nose, mouth and ears take single seed vertices; none may be empty.
  CheckMap(model, map, {}, 0.2);
}

TEST(PartMap, JsonRoundTripAndErrors) {
  const PartMap map = BuildPartMap(MannequinModel());
  const fs::path p = hoi::testing::ProcessTempDir() / "parts.json";
  WritePartMap(p, map);
  const PartMap back = ReadPartMap(p);
  EXPECT_EQ(back.version, map.version);
  EXPECT_EQ(back.part_of_vertex, map.part_of_vertex);
  nlohmann::json j = ReadJsonFile(p);
  j["parts"][3]["vertices"].push_back(j["parts"][4]["vertices"][0]);
  WriteJsonFile(hoi::testing::ProcessTempDir() / "dup.json", j);
  EXPECT_THAT(hoi::testing::ErrorOf([&] { ReadPartMap(hoi::testing::ProcessTempDir() / "dup.json"); }),
              ::testing::HasSubstr("dup.json: vertex"));
}

}  // namespace
}  // namespace hoi::body
