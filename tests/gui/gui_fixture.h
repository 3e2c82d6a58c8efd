#pragma once
// A small dataset made in code for the GUI tests: a box-built humanoid (with a part map that
// names its head, torso, arms and legs), a coloured box object beside it, a shaded photo,
// masks, calibration and SMPL-X parameter files, imported into a fresh store; plus a
// template library. The ground-truth object pose is added as stage `ground_truth`.

#include <filesystem>
#include <string>
#include <vector>

#include "hoi/geometry/sim3.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::gui_test {

struct GuiFixture {
  std::filesystem::path root;         // everything lives here
  std::filesystem::path store;        // root/store.hoidb
  std::filesystem::path part_map;     // root/part_map.json
  std::filesystem::path templates;    // root/templates (<category>/*.obj)
  std::vector<std::string> samples;   // sample names, "box/s000", …
  std::vector<geometry::Sim3> truth;  // ground-truth object_from_canonical per sample (body frame)
  mesh::TriangleMesh human_body;      // the humanoid in the body frame
  Eigen::VectorXi part_of_vertex;     // its part ids
  Eigen::Vector3d cam_trans;          // body → camera translation, metres
};

// Builds the fixture under `root` (emptied first). Throws hoi::Error on failure. With `human`
// (body frame, metres, y down) the samples from index `human_from` on have that body instead
// of the humanoid; the part map file stays the humanoid's (so it does not fit them, as on
// real SMPL-X data), human_body and part_of_vertex too.
GuiFixture MakeGuiFixture(const std::filesystem::path& root, int num_samples = 3,
                          const mesh::TriangleMesh* human = nullptr, int human_from = 0);

// Writes an SMPL-X .npz of exactly `num_vertices` vertices (10,475 = the real model's count)
// made from the procedural mannequin (body::WriteMannequinModel, 5,518 vertices): faces split
// at their centroids, each new vertex with the mean weights, blend shapes and UVs of its face's
// corners. Synthetic, no licensed data. Returns `npz_path`.
std::filesystem::path WriteSmplxModelWithVertices(const std::filesystem::path& npz_path, int num_vertices);

// A real SMPL-X sample's body for MakeGuiFixture's `human`: the model of 10,475 vertices
// (WriteSmplxModelWithVertices) written to `dir`/smplx_10475.npz (`dir` emptied first) and its
// rest-pose mesh in the fixture's frame (y down, facing the camera).
struct SmplxTestBody {
  std::filesystem::path npz;
  mesh::TriangleMesh body;
};
SmplxTestBody WriteSmplxTestBody(const std::filesystem::path& dir);

// The filter's last two steps of `sample` (store::FilterStepsDone) as `annotator`: the
// current object mask saved as a version unchanged, and the contact parts `parts`.
void SaveMaskAndContacts(const std::filesystem::path& store, const std::string& sample, const std::string& annotator,
                         const std::vector<int>& parts = {1});

// An axis-aligned box [lo, hi] subdivided n×n per side (outward faces), optional colour.
mesh::TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n);

}  // namespace hoi::gui_test
