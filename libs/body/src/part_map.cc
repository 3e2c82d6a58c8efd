// The 34-part vertex map, derived from a model's skinning weights and rest geometry.

#include "hoi/body/part_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "hoi/body/smplx_joints.h"
#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"

namespace hoi::body {

namespace {

enum Part {
  kBottom,
  kBack,
  kTorso,
  kNeck,
  kHead,
  kJaw,
  kNose,
  kMouth,
  kEyeL,
  kEyeR,
  kEarL,
  kEarR,
  kShoulderL,
  kShoulderR,
  kUpperArmL,
  kUpperArmR,
  kElbowL,
  kElbowR,
  kLowerArmL,
  kLowerArmR,
  kPalmL,
  kPalmR,
  kFingersL,
  kFingersR,
  kHipL,
  kHipR,
  kUpperLegL,
  kUpperLegR,
  kKneeL,
  kKneeR,
  kLowerLegL,
  kLowerLegR,
  kFootL,
  kFootR
};
static_assert(kFootR + 1 == kNumParts);

namespace sj = smplx_joint;  // joint indices

}  // namespace

const std::vector<std::string>& PartNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"bottom", "back", "torso", "neck", "head", "jaw", "nose", "mouth"};
    for (const char* part : {"eye", "ear", "shoulder", "upper_arm", "elbow", "lower_arm", "palm", "fingers", "hip",
                             "upper_leg", "knee", "lower_leg", "foot"}) {
      n.push_back(std::string("left_") + part);
      n.push_back(std::string("right_") + part);
    }
    return n;
  }();
  return names;
}

int PartId(const std::string& name) {
  const auto& n = PartNames();
  const auto it = std::find(n.begin(), n.end(), name);
  return it == n.end() ? -1 : static_cast<int>(it - n.begin());
}

std::vector<std::vector<int>> PartMap::VerticesOfParts() const {
  std::vector<std::vector<int>> out(kNumParts);
  for (Eigen::Index v = 0; v < part_of_vertex.size(); ++v) {
    const int p = part_of_vertex[v];
    if (p >= 0 && p < kNumParts) out[p].push_back(static_cast<int>(v));
  }
  return out;
}

std::vector<std::vector<int>> PartNeighbours(const PartMap& map, const Faces& faces) {
  const Eigen::Index nv = map.part_of_vertex.size();
  std::vector<std::set<int>> adjacent(kNumParts);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c), b = faces(f, (c + 1) % 3);
      HOI_CHECK(a >= 0 && a < nv && b >= 0 && b < nv,
                "PartNeighbours: face {} uses a vertex outside the part map ({} vertices)", f, nv);
      const int pa = map.part_of_vertex[a], pb = map.part_of_vertex[b];
      if (pa == pb || pa < 0 || pb < 0 || pa >= kNumParts || pb >= kNumParts) continue;
      adjacent[pa].insert(pb);
      adjacent[pb].insert(pa);
    }
  }
  std::vector<std::vector<int>> out(kNumParts);
  for (int p = 0; p < kNumParts; ++p) out[p].assign(adjacent[p].begin(), adjacent[p].end());
  return out;
}

namespace {

using Eigen::Vector3d;

// Vertex adjacency from the faces.
std::vector<std::vector<int>> Neighbours(int nv, const Faces& faces) {
  std::vector<std::set<int>> s(nv);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c), b = faces(f, (c + 1) % 3);
      s[a].insert(b);
      s[b].insert(a);
    }
  }
  std::vector<std::vector<int>> out(nv);
  for (int v = 0; v < nv; ++v) out[v].assign(s[v].begin(), s[v].end());
  return out;
}

// Keeps each part's largest connected piece; other pieces join the neighbouring part they
// share most edges with. Repeats until stable.
void MakePartsConnected(std::vector<int>& part, const std::vector<std::vector<int>>& nbr) {
  const int nv = static_cast<int>(part.size());
  for (int iter = 0; iter < 20; ++iter) {
    std::vector<int> comp(nv, -1);
    std::vector<int> comp_size, comp_part;
    for (int v = 0; v < nv; ++v) {
      if (comp[v] >= 0) continue;
      const int id = static_cast<int>(comp_size.size());
      std::vector<int> stack = {v};
      comp[v] = id;
      int size = 0;
      while (!stack.empty()) {
        const int x = stack.back();
        stack.pop_back();
        ++size;
        for (int y : nbr[x]) {
          if (comp[y] < 0 && part[y] == part[v]) {
            comp[y] = id;
            stack.push_back(y);
          }
        }
      }
      comp_size.push_back(size);
      comp_part.push_back(part[v]);
    }
    std::vector<int> best(kNumParts, -1);
    for (int c = 0; c < static_cast<int>(comp_size.size()); ++c) {
      int& b = best[comp_part[c]];
      if (b < 0 || comp_size[c] > comp_size[b]) b = c;
    }
    bool changed = false;
    for (int c = 0; c < static_cast<int>(comp_size.size()); ++c) {
      if (best[comp_part[c]] == c) continue;
      std::array<int, kNumParts> votes{};
      for (int v = 0; v < nv; ++v) {
        if (comp[v] != c) continue;
        for (int y : nbr[v]) {
          if (comp[y] != c) ++votes[part[y]];
        }
      }
      const int target = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
      if (votes[target] == 0) continue;  // an isolated piece of the mesh: leave it
      for (int v = 0; v < nv; ++v) {
        if (comp[v] == c) part[v] = target;
      }
      changed = true;
    }
    if (!changed) break;
  }
}

}  // namespace

PartMap BuildPartMap(const SmplxModel& model) {
  const int nv = model.NumVertices();
  const Points& vt = model.Template();
  const Eigen::MatrixXd& w = model.SkinningWeights();
  const Points J = model.RestJoints();
  auto joint = [&](int j) -> Vector3d { return J.row(j).transpose(); };

  // The model's own body frame: left = right hip → left hip, up = pelvis → neck.
  Vector3d left = (joint(sj::kLHip) - joint(sj::kRHip)) + (joint(sj::kLShoulder) - joint(sj::kRShoulder));
  left.normalize();
  Vector3d up = joint(sj::kNeck) - joint(sj::kPelvis);
  up = (up - up.dot(left) * left).normalized();
  const Vector3d fwd = left.cross(up);
  const Vector3d origin = joint(sj::kPelvis);
  auto local = [&](const Vector3d& p) {
    return Vector3d((p - origin).dot(left), (p - origin).dot(up), (p - origin).dot(fwd));
  };
  std::vector<Vector3d> lv(nv);
  for (int v = 0; v < nv; ++v) lv[v] = local(vt.row(v).transpose());
  std::array<Vector3d, kNumJoints> lj;
  for (int j = 0; j < kNumJoints; ++j) lj[j] = local(joint(j));

  // Dominant joint (nearest joint for vertices without weights).
  std::vector<int> dom(nv, 0);
  for (int v = 0; v < nv; ++v) {
    if (w.row(v).maxCoeff(&dom[v]) <= 0.0) {
      double best = 1e300;
      for (int j = 0; j < kNumJoints; ++j) {
        const double d = (lv[v] - lj[j]).squaredNorm();
        if (d < best) {
          best = d;
          dom[v] = j;
        }
      }
    }
  }

  const double ied = std::max((lj[sj::kLEye] - lj[sj::kREye]).norm(), 1e-3);  // inter-eye distance
  const double hip_half = std::abs(lj[sj::kLHip].x() - lj[sj::kRHip].x()) * 0.5;

  // Mid-depth of the trunk at each height (for front/back), from trunk vertices in y bands.
  auto is_trunk = [](int j) { return j == sj::kPelvis || j == sj::kSpine1 || j == sj::kSpine2 || j == sj::kSpine3; };
  const double trunk_band = 0.03 * (lj[sj::kNeck].y() - lj[sj::kPelvis].y()) / 0.52;
  auto mid_depth = [&](double y) {
    double lo = 1e300, hi = -1e300;
    for (int v = 0; v < nv; ++v) {
      if (is_trunk(dom[v]) && std::abs(lv[v].y() - y) <= trunk_band) {
        lo = std::min(lo, lv[v].z());
        hi = std::max(hi, lv[v].z());
      }
    }
    return lo <= hi ? 0.5 * (lo + hi) : 0.0;
  };

  // Projection parameter of p on the segment a→b (0 at a, 1 at b).
  auto along = [&](const Vector3d& p, int a, int b) {
    const Vector3d ab = lj[b] - lj[a];
    return (p - lj[a]).dot(ab) / ab.squaredNorm();
  };

  std::vector<int> part(nv, kTorso);
  for (int v = 0; v < nv; ++v) {
    const Vector3d& p = lv[v];
    const int j = dom[v];
    const bool is_left = p.x() >= 0;
    auto side = [&](int left_part) { return is_left ? left_part : left_part + 1; };
    if (j >= 25) {
      part[v] = j < 40 ? kFingersL : kFingersR;
    } else if (j == sj::kLWrist || j == sj::kRWrist) {
      part[v] = j == sj::kLWrist ? kPalmL : kPalmR;
    } else if (j == sj::kLEye || j == sj::kREye) {
      part[v] = j == sj::kLEye ? kEyeL : kEyeR;
    } else if (j == sj::kLCollar || j == sj::kRCollar) {
      part[v] = j == sj::kLCollar ? kShoulderL : kShoulderR;
    } else if (j == sj::kLShoulder || j == sj::kRShoulder || j == sj::kLElbow || j == sj::kRElbow) {
      const bool l = j == sj::kLShoulder || j == sj::kLElbow;
      const int sh = l ? sj::kLShoulder : sj::kRShoulder, el = l ? sj::kLElbow : sj::kRElbow,
                wr = l ? sj::kLWrist : sj::kRWrist;
      const double upper_len = (lj[el] - lj[sh]).norm(), lower_len = (lj[wr] - lj[el]).norm();
      const double t_up = along(p, sh, el), t_low = along(p, el, wr);
      const bool elbow =
          (j == sh && (1.0 - t_up) * upper_len < 0.2 * lower_len) || (j == el && t_low * lower_len < 0.2 * lower_len);
      if (elbow)
        part[v] = l ? kElbowL : kElbowR;
      else
        part[v] = j == sh ? (l ? kUpperArmL : kUpperArmR) : (l ? kLowerArmL : kLowerArmR);
    } else if (j == sj::kLKnee || j == sj::kRKnee || j == sj::kLHip || j == sj::kRHip) {
      const bool l = j == sj::kLHip || j == sj::kLKnee;
      const int hp = l ? sj::kLHip : sj::kRHip, kn = l ? sj::kLKnee : sj::kRKnee, an = l ? sj::kLAnkle : sj::kRAnkle;
      const double upper_len = (lj[kn] - lj[hp]).norm(), lower_len = (lj[an] - lj[kn]).norm();
      const double t_up = along(p, hp, kn), t_low = along(p, kn, an);
      if ((j == hp && (1.0 - t_up) * upper_len < 0.15 * lower_len) ||
          (j == kn && t_low * lower_len < 0.15 * lower_len)) {
        part[v] = l ? kKneeL : kKneeR;
      } else if (j == kn) {
        part[v] = l ? kLowerLegL : kLowerLegR;
      } else if (t_up < 0.22 && std::abs(p.x()) > std::abs(lj[hp].x()) && p.z() >= mid_depth(p.y()) - 0.1 * upper_len) {
        part[v] = l ? kHipL : kHipR;  // outer top of the thigh
      } else if (t_up < 0.2 && p.z() < lj[hp].z() - 0.05 * upper_len) {
        part[v] = kBottom;  // back of the thigh top: the buttock crease
      } else {
        part[v] = l ? kUpperLegL : kUpperLegR;
      }
    } else if (j == sj::kLAnkle || j == sj::kRAnkle || j == sj::kLFoot || j == sj::kRFoot) {
      part[v] = (j == sj::kLAnkle || j == sj::kLFoot) ? kFootL : kFootR;
    } else if (j == sj::kNeck) {
      part[v] = kNeck;
    } else if (j == sj::kHead) {
      part[v] = kHead;
    } else if (j == sj::kJaw) {
      part[v] = kJaw;
    } else if (is_trunk(j)) {
      const bool front = p.z() >= mid_depth(p.y());
      if (j == sj::kPelvis && !front && p.y() < lj[sj::kPelvis].y() + 0.3 * hip_half) {
        part[v] = kBottom;
      } else if (j == sj::kPelvis && std::abs(p.x()) > 1.2 * hip_half && p.y() < lj[sj::kPelvis].y() + 0.6 * hip_half) {
        part[v] = side(kHipL);
      } else {
        part[v] = front ? kTorso : kBack;
      }
    }
  }

  // Face regions on the head and jaw, placed from the eye joints.
  auto in_face = [&](int v) { return part[v] == kHead || part[v] == kJaw; };
  const Vector3d eye_mid = 0.5 * (lj[sj::kLEye] + lj[sj::kREye]);
  // The front-most head/jaw vertex near the midline between a height window.
  auto front_most = [&](double y_lo, double y_hi, int* out) {
    double best = -1e300;
    *out = -1;
    for (int v = 0; v < nv; ++v) {
      if (!in_face(v) || std::abs(lv[v].x() - eye_mid.x()) > 0.35 * ied) continue;
      if (lv[v].y() < y_lo || lv[v].y() > y_hi) continue;
      if (lv[v].z() > best) {
        best = lv[v].z();
        *out = v;
      }
    }
    return *out >= 0;
  };
  auto grow = [&](const Vector3d& centre, double radius, int target, bool require_front) {
    int count = 0;
    for (int v = 0; v < nv; ++v) {
      if (!in_face(v) || (lv[v] - centre).norm() > radius) continue;
      if (require_front && lv[v].z() < lj[sj::kHead].z()) continue;
      part[v] = target;
      ++count;
    }
    return count;
  };
  // Nearest head/jaw vertex to a point, used when a region caught no vertex (coarse meshes).
  auto seed = [&](const Vector3d& centre, int target) {
    int best = -1;
    double bd = 1e300;
    std::array<int, kNumParts> count{};
    for (int v = 0; v < nv; ++v) ++count[part[v]];
    for (int v = 0; v < nv; ++v) {
      if (!in_face(v) || count[part[v]] <= 1) continue;
      const double d = (lv[v] - centre).squaredNorm();
      if (d < bd) {
        bd = d;
        best = v;
      }
    }
    if (best >= 0) part[best] = target;
  };
  int nose_tip = -1, chin = -1;
  Vector3d nose_c = eye_mid + Vector3d(0, -0.5 * ied, 0.5 * ied);
  if (front_most(eye_mid.y() - 0.9 * ied, eye_mid.y() - 0.2 * ied, &nose_tip)) nose_c = lv[nose_tip];
  Vector3d mouth_c = eye_mid + Vector3d(0, -1.15 * ied, 0.5 * ied);
  if (front_most(eye_mid.y() - 1.4 * ied, eye_mid.y() - 0.95 * ied, &chin)) mouth_c = lv[chin];
  for (int s = 0; s < 2; ++s) {
    const int eye_joint = s == 0 ? sj::kLEye : sj::kREye;
    if (grow(lj[eye_joint], 0.5 * ied, s == 0 ? kEyeL : kEyeR, true) == 0) {
      bool any = false;
      for (int v = 0; v < nv; ++v) any = any || part[v] == (s == 0 ? kEyeL : kEyeR);
      if (!any) seed(lj[eye_joint], s == 0 ? kEyeL : kEyeR);
    }
  }
  if (grow(nose_c, 0.4 * ied, kNose, true) == 0) seed(nose_c, kNose);
  if (grow(mouth_c, 0.45 * ied, kMouth, true) == 0) seed(mouth_c, kMouth);
  for (int s = 0; s < 2; ++s) {
    // Ear: the laterally outermost head vertex near eye height.
    int ear = -1;
    double best = -1e300;
    for (int v = 0; v < nv; ++v) {
      if (part[v] != kHead || std::abs(lv[v].y() - eye_mid.y()) > 0.6 * ied) continue;
      const double lat = s == 0 ? lv[v].x() : -lv[v].x();
      if (lat > best) {
        best = lat;
        ear = v;
      }
    }
    const Vector3d ear_c = ear >= 0 ? lv[ear] : lj[sj::kHead] + Vector3d(s == 0 ? ied : -ied, 0, 0);
    int n = 0;
    for (int v = 0; v < nv; ++v) {
      if (part[v] == kHead && (lv[v] - ear_c).norm() <= 0.4 * ied) {
        part[v] = s == 0 ? kEarL : kEarR;
        ++n;
      }
    }
    if (n == 0) seed(ear_c, s == 0 ? kEarL : kEarR);
  }

  MakePartsConnected(part, Neighbours(nv, model.FaceIndices()));

  PartMap map;
  map.version = "hoikit-partmap/1:" + model.Fingerprint();
  map.part_of_vertex = Eigen::Map<const Eigen::VectorXi>(part.data(), nv);
  return map;
}

void WritePartMap(const std::filesystem::path& path, const PartMap& map) {
  nlohmann::json j;
  j["format"] = "hoikit-partmap/1";
  j["version"] = map.version;
  j["num_vertices"] = map.part_of_vertex.size();
  nlohmann::json parts = nlohmann::json::array();
  const auto lists = map.VerticesOfParts();
  for (int p = 0; p < kNumParts; ++p) parts.push_back({{"id", p}, {"name", PartNames()[p]}, {"vertices", lists[p]}});
  j["parts"] = parts;
  WriteJsonFile(path, j, -1);
}

PartMap ReadPartMap(const std::filesystem::path& path) {
  const std::string file = path.string();
  const nlohmann::json j = ReadJsonFile(path);
  HOI_CHECK(j.is_object() && j.value("format", "") == "hoikit-partmap/1",
            "{}: not a part map (expected \"format\": \"hoikit-partmap/1\")", file);
  HOI_CHECK(j.contains("num_vertices") && j["num_vertices"].is_number_integer(), "{}: missing 'num_vertices'", file);
  HOI_CHECK(j.contains("parts") && j["parts"].is_array(), "{}: missing 'parts' list", file);
  const int nv = j["num_vertices"].get<int>();
  HOI_CHECK(nv >= 0, "{}: negative 'num_vertices'", file);
  PartMap map;
  map.version = j.value("version", "");
  map.part_of_vertex = Eigen::VectorXi::Constant(nv, -1);
  std::vector<bool> seen(kNumParts, false);
  for (const auto& p : j["parts"]) {
    HOI_CHECK(p.contains("id") && p.contains("name") && p.contains("vertices"),
              "{}: a part lacks 'id', 'name' or 'vertices'", file);
    const int id = p["id"].get<int>();
    const std::string name = p["name"].get<std::string>();
    HOI_CHECK(id >= 0 && id < kNumParts, "{}: part id {} outside [0, {})", file, id, kNumParts);
    HOI_CHECK(PartNames()[id] == name, "{}: part {} is named '{}', expected '{}'", file, id, name, PartNames()[id]);
    HOI_CHECK(!seen[id], "{}: part '{}' listed twice", file, name);
    seen[id] = true;
    for (const auto& vj : p["vertices"]) {
      const int v = vj.get<int>();
      HOI_CHECK(v >= 0 && v < nv, "{}: part '{}' lists vertex {} outside [0, {})", file, name, v, nv);
      HOI_CHECK(map.part_of_vertex[v] < 0, "{}: vertex {} is in part '{}' and part '{}'", file, v,
                PartNames()[map.part_of_vertex[v]], name);
      map.part_of_vertex[v] = id;
    }
  }
  for (int v = 0; v < nv; ++v) {
    HOI_CHECK(map.part_of_vertex[v] >= 0, "{}: vertex {} belongs to no part", file, v);
  }
  return map;
}

}  // namespace hoi::body
