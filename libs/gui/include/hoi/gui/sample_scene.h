#pragma once
// Everything the apps show about one sample, loaded from a store: the photo, its camera,
// the human and the object meshes in the camera's world frame (dataset body frame +
// smplx cam_trans), the object pose of a chosen stage, and the masks.

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hoi/camera/pinhole_camera.h"
#include "hoi/mesh/triangle_mesh.h"
#include "hoi/store/annotation_store.h"
#include "hoi/store/sample_masks.h"

namespace hoi::gui {

struct SampleScene {
  store::Sample sample;
  store::SampleAssets assets;
  cv::Mat photo;                          // RGB CV_8UC3
  camera::PinholeCamera camera;           // world → camera (world = body frame + cam_trans)
  geometry::Sim3 world_from_body;         // translation = cam_trans (metres)
  mesh::TriangleMesh human;               // world frame; 0 vertices when the sample has none
  mesh::TriangleMesh object_canonical;    // canonical object mesh of mesh_version (its poses map it)
  int mesh_version = 1;                   // the object mesh version shown (the latest unless asked)
  int latest_mesh_version = 1;            // the sample's latest object mesh version
  std::optional<store::ObjectPose> pose;  // the loaded stage's latest pose of mesh_version
  std::string pose_stage;                 // which stage `pose` is ("" when none: identity)
  cv::Mat person_mask;                    // 0/255, photo size (store::LoadCurrentMask; zeros when none)
  cv::Mat object_mask;                    // 0/255, photo size: the current mask cropped to the photo
                                          // (store::LoadCurrentMask; zeros when none)
  store::MaskCanvas object_canvas;        // the current object mask on its whole canvas, which may
                                          // extend beyond the photo (store::LoadCurrentMaskCanvas;
                                          // empty mask when none)
  int object_mask_version = 0;            // 0: not an edited version

  // object_from_canonical of the loaded pose (identity when none), body frame.
  geometry::Sim3 ObjectPose() const;
  // The object in the world frame for a body-frame pose object_from_canonical.
  mesh::TriangleMesh ObjectInWorld(const geometry::Sim3& object_from_canonical) const;
};

// Loads a sample with object mesh version `mesh_version` (0: the latest); the object pose is
// the latest pose of that version of the first stage in `stage_preference` that has one.
// Throws hoi::Error naming the sample and file on missing or broken assets.
SampleScene LoadSampleScene(const store::AnnotationStore& store, const std::string& sample,
                            const std::vector<std::string>& stage_preference, int mesh_version = 0);

// A text naming everything LoadSampleScene(store, sample, stage_preference) reads that can
// change: the sample's content hash, the latest object mesh version (id and hash), the id of
// the pose it would pick, and the current person and object mask versions. Equal bases mean
// an equal scene, so it keys what is derived from a scene (the queue's ordering figures, a
// prefetched scene). A few indexed queries, no file read.
std::string SceneBasis(const store::AnnotationStore& store, const std::string& sample,
                       const std::vector<std::string>& stage_preference);

// One object mesh version of a sample with its pose (as in SampleScene): for showing another
// version (e.g. the previous reconstruction) next to the loaded one.
struct ObjectVersionView {
  int version = 1;
  mesh::TriangleMesh canonical;
  std::optional<store::ObjectPose> pose;  // latest of the first preferred stage with one
  std::string pose_stage;
  geometry::Sim3 ObjectPose() const { return pose ? pose->object_from_canonical : geometry::Sim3::Identity(); }
};
ObjectVersionView LoadObjectVersion(const store::AnnotationStore& store, const std::string& sample, int version,
                                    const std::vector<std::string>& stage_preference);

// Encodes a 0/255 mask as PNG bytes.
std::vector<std::uint8_t> EncodeMaskPng(const cv::Mat& mask);

// Pixel rectangle around a mask's foreground (or `box` when given) grown by `grow` (fraction
// of its size) and clipped to the image; the whole image when both are empty.
cv::Rect CropRect(const cv::Mat& mask, const std::optional<std::array<double, 4>>& box, double grow);

}  // namespace hoi::gui
