#pragma once
// The object mesh a pose places: the one place that turns a sample's mesh version (the
// imported file, or a re-reconstruction kept in the store) into a TriangleMesh.

#include <string>

#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"

namespace hoi::store {

// Canonical object mesh `version` of `sample` (0: its latest version), vertices in metres in
// the version's own frame (ObjectPose::object_from_canonical maps it to the body frame).
// Throws hoi::Error naming the sample, version and file when it is missing or unreadable.
mesh::TriangleMesh LoadObjectMesh(const AnnotationStore& store, const std::string& sample, int version = 0);

// The mesh version of the pose (LoadObjectMesh(store, sample, pose.mesh_version)).
inline mesh::TriangleMesh LoadObjectMesh(const AnnotationStore& store, const std::string& sample,
                                         const ObjectPose& pose) {
  return LoadObjectMesh(store, sample, pose.mesh_version);
}

// The sample's latest mesh version number (1 for a sample without a recorded version).
int LatestMeshVersion(const AnnotationStore& store, const std::string& sample);

}  // namespace hoi::store
