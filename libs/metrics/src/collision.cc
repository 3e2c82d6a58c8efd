#include "hoi/metrics/collision.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/AABB.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "hoi/core/error.h"
#include "hoi/metrics/object_pose.h"

namespace hoi::metrics {

namespace {

using Box = Eigen::AlignedBox3d;

std::shared_ptr<fcl::BVHModel<fcl::AABBd>> BuildFclModel(const mesh::TriangleMesh& m) {
  auto model = std::make_shared<fcl::BVHModel<fcl::AABBd>>();
  std::vector<fcl::Vector3d> points(static_cast<std::size_t>(m.NumVertices()));
  for (int i = 0; i < m.NumVertices(); ++i) points[i] = m.vertices.row(i).transpose();
  std::vector<fcl::Triangle> triangles(static_cast<std::size_t>(m.NumFaces()));
  for (int f = 0; f < m.NumFaces(); ++f) {
    triangles[f] = fcl::Triangle(m.faces(f, 0), m.faces(f, 1), m.faces(f, 2));
  }
  model->beginModel(m.NumFaces(), m.NumVertices());
  model->addSubModel(points, triangles);
  model->endModel();
  return model;
}

struct UnionFind {
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[b] = a;
  }
  std::vector<int> parent;
};

Box BoxOf(const geometry::Points& p) {
  Box box;
  for (Eigen::Index i = 0; i < p.rows(); ++i) box.extend(p.row(i).transpose());
  return box;
}

struct SideResult {
  double depth_sum = 0;  // in the query frame's units
  int inside = 0;
  int queries = 0;
};

// Inside-depth of `samples` (on faces `sample_faces` of the mesh verts/faces, all in the frame
// of `other`) with respect to the mesh of `other`. `flagged` marks faces that the other
// surface crosses; nullptr disables propagation.
SideResult InsideSide(const geometry::Points& verts, const geometry::Faces& faces, const std::vector<int>& welded,
                      const geometry::Points& samples, const Eigen::VectorXi& sample_faces,
                      const geometry::MeshQuery& other, const Box& other_box,
                      const std::vector<HoleSphere>& other_holes, const std::vector<char>* flagged,
                      double hole_margin) {
  SideResult r;
  const int num_faces = static_cast<int>(faces.rows());
  std::vector<char> single;  // face whose samples are tested one by one
  std::vector<int> component;
  if (flagged) {
    single.assign(num_faces, 0);
    for (int f = 0; f < num_faces; ++f) {
      if ((*flagged)[f]) {
        single[f] = 1;
        continue;
      }
      if (other_holes.empty()) continue;
      Box fb;
      for (int k = 0; k < 3; ++k) fb.extend(verts.row(faces(f, k)).transpose());
      for (const HoleSphere& h : other_holes) {
        if (fb.exteriorDistance(h.centre) <= hole_margin * h.radius + 1e-9) {
          single[f] = 1;
          break;
        }
      }
    }
    UnionFind uf(num_faces);
    std::vector<int> owner(static_cast<std::size_t>(verts.rows()), -1);
    for (int f = 0; f < num_faces; ++f) {
      if (single[f]) continue;
      for (int k = 0; k < 3; ++k) {
        int& o = owner[welded[faces(f, k)]];
        if (o < 0) {
          o = f;
        } else {
          uf.Union(o, f);
        }
      }
    }
    component.resize(num_faces);
    for (int f = 0; f < num_faces; ++f) component[f] = uf.Find(f);
  }
  std::unordered_map<int, bool> component_inside;
  const Box grown = other_box;
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    const Eigen::Vector3d p = samples.row(i).transpose();
    if (!grown.contains(p)) continue;  // outside the bounding box: outside the mesh
    bool inside;
    const int f = sample_faces[i];
    if (flagged && !single[f]) {
      auto it = component_inside.find(component[f]);
      if (it == component_inside.end()) {
        ++r.queries;
        inside = other.WindingNumber(p) > 0.5;
        component_inside.emplace(component[f], inside);
      } else {
        inside = it->second;
      }
    } else {
      ++r.queries;
      inside = other.WindingNumber(p) > 0.5;
    }
    if (inside) {
      ++r.inside;
      r.depth_sum += other.Closest(p).distance;
    }
  }
  return r;
}

}  // namespace

namespace {

// The faces of `m` whose bounding box meets `box` (a triangle pair can only intersect inside
// the overlap of the two meshes' bounding boxes), as a sub-mesh with the original face ids.
mesh::TriangleMesh FacesMeeting(const mesh::TriangleMesh& m, const Box& box, std::vector<int>* ids) {
  ids->clear();
  for (int f = 0; f < m.NumFaces(); ++f) {
    Box fb;
    for (int k = 0; k < 3; ++k) fb.extend(m.vertices.row(m.faces(f, k)).transpose());
    if (fb.intersects(box)) ids->push_back(f);
  }
  mesh::TriangleMesh sub;
  sub.vertices = m.vertices;  // unreferenced vertices cost FCL nothing but a copy
  sub.faces.resize(static_cast<Eigen::Index>(ids->size()), 3);
  for (std::size_t i = 0; i < ids->size(); ++i) sub.faces.row(static_cast<Eigen::Index>(i)) = m.faces.row((*ids)[i]);
  return sub;
}

Box FacesBox(const mesh::TriangleMesh& m) {
  Box box;
  for (int f = 0; f < m.NumFaces(); ++f) {
    for (int k = 0; k < 3; ++k) box.extend(m.vertices.row(m.faces(f, k)).transpose());
  }
  return box;
}

}  // namespace

IntersectionCheck IntersectMeshes(const mesh::TriangleMesh& a, const mesh::TriangleMesh& b, int max_pairs) {
  IntersectionCheck out;
  if (a.NumFaces() == 0 || b.NumFaces() == 0) return out;
  // Cull to the faces that meet the overlap of the bounding boxes, twice (the second pass
  // uses the boxes of the faces kept); no overlap: no pair, and FCL is not needed at all.
  std::vector<int> ids_a, ids_b;
  Box overlap = FacesBox(a).intersection(FacesBox(b));
  if (overlap.isEmpty()) return out;
  mesh::TriangleMesh sub_a = FacesMeeting(a, overlap, &ids_a);
  mesh::TriangleMesh sub_b = FacesMeeting(b, overlap, &ids_b);
  if (ids_a.empty() || ids_b.empty()) return out;
  overlap = FacesBox(sub_a).intersection(FacesBox(sub_b));
  if (overlap.isEmpty()) return out;
  std::vector<int> keep_a, keep_b;
  sub_a = FacesMeeting(sub_a, overlap, &keep_a);
  sub_b = FacesMeeting(sub_b, overlap, &keep_b);
  if (keep_a.empty() || keep_b.empty()) return out;
  fcl::CollisionObjectd oa(BuildFclModel(sub_a), fcl::Transform3d::Identity());
  fcl::CollisionObjectd ob(BuildFclModel(sub_b), fcl::Transform3d::Identity());
  fcl::CollisionRequestd request(static_cast<std::size_t>(max_pairs), /*enable_contact=*/false);
  fcl::CollisionResultd result;
  fcl::collide(&oa, &ob, request, result);
  out.intersecting_pairs = static_cast<int>(result.numContacts());
  out.truncated = out.intersecting_pairs >= max_pairs;
  out.pairs.reserve(result.numContacts());
  for (std::size_t i = 0; i < result.numContacts(); ++i) {
    const auto& c = result.getContact(i);
    out.pairs.emplace_back(ids_a[keep_a[c.b1]], ids_b[keep_b[c.b2]]);
  }
  return out;
}

std::vector<HoleSphere> FindHoles(const mesh::TriangleMesh& m) {
  const std::vector<int> rep = WeldedVertexIds(m);
  std::vector<std::uint64_t> keys;
  keys.reserve(static_cast<std::size_t>(m.NumFaces()) * 3);
  for (int f = 0; f < m.NumFaces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int a = rep[m.faces(f, k)], b = rep[m.faces(f, (k + 1) % 3)];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      keys.push_back((static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b));
    }
  }
  std::sort(keys.begin(), keys.end());
  UnionFind uf(m.NumVertices());
  std::vector<char> on_boundary(static_cast<std::size_t>(m.NumVertices()), 0);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1) {
      const int a = static_cast<int>(keys[i] >> 32), b = static_cast<int>(keys[i] & 0xffffffffu);
      on_boundary[a] = on_boundary[b] = 1;
      uf.Union(a, b);
    }
    i = j;
  }
  std::unordered_map<int, std::vector<int>> loops;
  for (int v = 0; v < m.NumVertices(); ++v) {
    if (on_boundary[v]) loops[uf.Find(v)].push_back(v);
  }
  std::vector<HoleSphere> holes;
  for (const auto& [root, vs] : loops) {
    HoleSphere h;
    h.centre.setZero();
    for (int v : vs) h.centre += m.vertices.row(v).transpose();
    h.centre /= static_cast<double>(vs.size());
    for (int v : vs) h.radius = std::max(h.radius, (m.vertices.row(v).transpose() - h.centre).norm());
    holes.push_back(h);
  }
  return holes;
}

CollisionEvaluator::CollisionEvaluator(const mesh::TriangleMesh& human, const mesh::TriangleMesh& object_canonical,
                                       const mesh::SurfaceSamples& object_samples, const CollisionOptions& options)
    : human_(human), object_(object_canonical), object_samples_(object_samples), options_(options) {
  HOI_CHECK(human.NumVertices() > 0 && human.NumFaces() > 0,
            "human mesh: empty ({} vertices, {} faces); collision needs a surface", human.NumVertices(),
            human.NumFaces());
  HOI_CHECK(object_canonical.NumVertices() > 0 && object_canonical.NumFaces() > 0,
            "object mesh: empty ({} vertices, {} faces); collision needs a surface", object_canonical.NumVertices(),
            object_canonical.NumFaces());
  HOI_CHECK(object_samples.points.rows() > 0 && object_samples.faces.size() == object_samples.points.rows(),
            "collision: object samples missing or without faces");
  HOI_CHECK(options.human_samples > 0, "collision: human_samples must be positive");
  human.Validate("human mesh");
  object_canonical.Validate("object mesh");
  human_samples_ = mesh::SampleSurface(human, options.human_samples, options.human_seed);
  human_query_ = std::make_unique<geometry::MeshQuery>(human.vertices, human.faces);
  object_query_ = std::make_unique<geometry::MeshQuery>(object_canonical.vertices, object_canonical.faces);
  human_welded_ = WeldedVertexIds(human);
  object_welded_ = WeldedVertexIds(object_canonical);
  human_holes_ = FindHoles(human);
  object_holes_ = FindHoles(object_canonical);
  if (options.grid) {
    human_grid_ =
        std::make_unique<geometry::InsideDistanceGrid>(*human_query_, options.grid_resolution, options.grid_padding);
    object_grid_ =
        std::make_unique<geometry::InsideDistanceGrid>(*object_query_, options.grid_resolution, options.grid_padding);
  }
}

CollisionEvaluator::~CollisionEvaluator() = default;

CollisionResult CollisionEvaluator::Evaluate(const geometry::Sim3& cam_from_object, double size) const {
  HOI_CHECK(cam_from_object.IsValid(), "collision: invalid object pose (scale {})", cam_from_object.scale);
  HOI_CHECK(std::isfinite(size) && size > 0, "collision: object Size must be positive, got {}", size);
  CollisionResult r;
  r.object_samples = static_cast<int>(object_samples_.points.rows());
  r.human_samples = static_cast<int>(human_samples_.points.rows());

  const mesh::TriangleMesh object_in_cam = object_.Transformed(cam_from_object);
  const geometry::Sim3 object_from_cam = cam_from_object.Inverse();
  const geometry::Points human_in_object = object_from_cam.Apply(human_.vertices);
  const geometry::Points human_samples_in_object = object_from_cam.Apply(human_samples_.points);
  const geometry::Points object_samples_in_cam = cam_from_object.Apply(object_samples_.points);

  std::vector<char> object_flagged, human_flagged;
  const std::vector<char>* object_flag_ptr = nullptr;
  const std::vector<char>* human_flag_ptr = nullptr;
  if (options_.precheck) {
    const IntersectionCheck check = IntersectMeshes(object_in_cam, human_);
    r.intersecting_pairs = check.intersecting_pairs;
    r.pairs_truncated = check.truncated;
    if (!check.truncated) {
      object_flagged.assign(static_cast<std::size_t>(object_.NumFaces()), 0);
      human_flagged.assign(static_cast<std::size_t>(human_.NumFaces()), 0);
      for (const auto& [fo, fh] : check.pairs) {
        object_flagged[fo] = 1;
        human_flagged[fh] = 1;
      }
      object_flag_ptr = &object_flagged;
      human_flag_ptr = &human_flagged;
    }
  }
  // Holes of the object in the frame of its query (canonical) are object_holes_ as stored.
  const SideResult oh =
      InsideSide(object_in_cam.vertices, object_.faces, object_welded_, object_samples_in_cam, object_samples_.faces,
                 *human_query_, BoxOf(human_.vertices), human_holes_, object_flag_ptr, options_.hole_margin);
  const SideResult ho =
      InsideSide(human_in_object, human_.faces, human_welded_, human_samples_in_object, human_samples_.faces,
                 *object_query_, BoxOf(object_.vertices), object_holes_, human_flag_ptr, options_.hole_margin);
  r.object_samples_inside = oh.inside;
  r.human_samples_inside = ho.inside;
  r.winding_queries = oh.queries + ho.queries;
  r.object_in_human_m = oh.depth_sum / r.object_samples;
  // Distances measured in the canonical object frame scale by s into the camera frame.
  r.human_in_object_m = ho.depth_sum * cam_from_object.scale / r.human_samples;
  r.value = (r.object_in_human_m + r.human_in_object_m) / size;
  if (human_grid_ && object_grid_) {
    // Object vertices in the human's grid (camera frame); human vertices in the object's grid
    // (canonical frame, distances × s).
    double sum = 0;
    for (Eigen::Index i = 0; i < object_in_cam.vertices.rows(); ++i) {
      sum += human_grid_->Sample(object_in_cam.vertices.row(i).transpose());
    }
    double sum_h = 0;
    for (Eigen::Index i = 0; i < human_in_object.rows(); ++i) {
      sum_h += object_grid_->Sample(human_in_object.row(i).transpose());
    }
    r.grid_sum_m = sum + cam_from_object.scale * sum_h;
  }
  return r;
}

}  // namespace hoi::metrics
