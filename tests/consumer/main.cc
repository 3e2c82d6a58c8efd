// A program outside hoikit built against the installed CMake package (find_package(hoikit)):
// Co² (docs/metrics.md §3–5) of a synthetic sample with a closed-form answer, and a store
// created through hoi::store. Exits 1 with the values when a result differs.
//
// Sample: the "human" is a 1 m cube centred at the origin (all 8 vertices one body part); the
// object is a 0.2 m cube posed at scale 1.5 (a 0.3 m cube, Size 0.3 m) at the centre, so the
// object lies wholly inside the human:
//   collision = (mean depth of object samples in the human = 0.5 − 0.15 m) / Size = 0.35 / 0.3
//   contact   = (distance of every human corner to the object = √3 · 0.35 m) / Size
//   Co²       = tanh(collision / 2) + tanh(contact / 2)        (squash 2σ(x) − 1)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "hoi/body/part_map.h"
#include "hoi/core/version.h"
#include "hoi/mesh/primitives.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/store/annotation_store.h"

namespace {

bool Near(const char* what, double got, double want, double tol) {
  const bool ok = std::abs(got - want) <= tol;
  std::printf("%-10s %.6f (closed form %.6f)%s\n", what, got, want, ok ? "" : "  <-- MISMATCH");
  return ok;
}

}  // namespace

int main() {
  using namespace hoi;
  const mesh::TriangleMesh human = mesh::MakeBox(Eigen::Vector3d::Constant(0.5));
  const mesh::TriangleMesh object = mesh::MakeBox(Eigen::Vector3d::Constant(0.1));
  geometry::Sim3 pose;
  pose.scale = 1.5;
  const double size = metrics::ObjectSize(object) * pose.scale;

  metrics::CollisionEvaluator collision_evaluator(human, object, mesh::SampleSurface(object, 2000, 7));
  const metrics::CollisionResult collision = collision_evaluator.Evaluate(pose, size);

  body::PartMap part_map;
  part_map.version = "consumer";
  part_map.part_of_vertex = Eigen::VectorXi::Zero(human.NumVertices());
  const metrics::ContactResult contact = metrics::ContactDistance(pose.Inverse().Apply(human.vertices), part_map, {0},
                                                                  collision_evaluator.ObjectQuery(), pose.scale, size);
  const double co2 = metrics::Co2(collision.value, contact.value);

  const double want_collision = 0.35 / 0.3, want_contact = std::sqrt(3.0) * 0.35 / 0.3;
  bool ok = Near("size", size, 0.3, 1e-12);
  ok &= Near("collision", collision.value, want_collision, 1e-9);
  ok &= Near("contact", contact.value, want_contact, 1e-9);
  ok &= Near("co2", co2, std::tanh(want_collision / 2) + std::tanh(want_contact / 2), 1e-9);

  const std::filesystem::path store_path =
      std::filesystem::temp_directory_path() / ("hoi_consumer_" + NewId() + ".hoidb");
  {
    store::OpenOptions open;
    open.create = true;
    const store::AnnotationStore st = store::AnnotationStore::Open(store_path, open);
    std::printf("store      schema %d (this hoikit: %d), hoikit %s\n", st.schema_version(), store::SchemaVersion(),
                Version().c_str());
    ok &= st.schema_version() == store::SchemaVersion();
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(store_path.string() + suffix);
  return ok ? 0 : 1;
}
