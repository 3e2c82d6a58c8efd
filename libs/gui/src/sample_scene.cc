#include "hoi/gui/sample_scene.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hoi/body/smplx_model.h"
#include "hoi/core/error.h"
#include "hoi/image/image.h"
#include "hoi/store/object_meshes.h"

namespace hoi::gui {

geometry::Sim3 SampleScene::ObjectPose() const {
  return pose ? pose->object_from_canonical : geometry::Sim3::Identity();
}

mesh::TriangleMesh SampleScene::ObjectInWorld(const geometry::Sim3& object_from_canonical) const {
  return object_canonical.Transformed(world_from_body * object_from_canonical);
}

std::vector<std::uint8_t> EncodeMaskPng(const cv::Mat& mask) {
  std::vector<std::uint8_t> out;
  HOI_CHECK(cv::imencode(".png", mask, out), "EncodeMaskPng: PNG encoding failed");
  return out;
}

cv::Rect CropRect(const cv::Mat& mask, const std::optional<std::array<double, 4>>& box, double grow) {
  const cv::Rect full(0, 0, mask.cols, mask.rows);
  cv::Rect r;
  if (box) {
    r = cv::Rect(cv::Point(static_cast<int>((*box)[0]), static_cast<int>((*box)[1])),
                 cv::Point(static_cast<int>((*box)[2]) + 1, static_cast<int>((*box)[3]) + 1));
  } else if (!mask.empty() && cv::countNonZero(mask) > 0) {
    r = cv::boundingRect(mask);
  } else {
    return full;
  }
  const int gx = static_cast<int>(r.width * grow), gy = static_cast<int>(r.height * grow);
  r = cv::Rect(r.x - gx, r.y - gy, r.width + 2 * gx, r.height + 2 * gy) & full;
  return r.area() > 0 ? r : full;
}

ObjectVersionView LoadObjectVersion(const store::AnnotationStore& store, const std::string& name, int version,
                                    const std::vector<std::string>& stage_preference) {
  ObjectVersionView v;
  v.version = version == 0 ? store::LatestMeshVersion(store, name) : version;
  v.canonical = store::LoadObjectMesh(store, name, v.version);
  for (const std::string& stage : stage_preference) {
    if (auto p = store.LatestPose(name, stage, v.version)) {
      v.pose = *p;
      v.pose_stage = stage;
      break;
    }
  }
  return v;
}

std::string SceneBasis(const store::AnnotationStore& store, const std::string& name,
                       const std::vector<std::string>& stage_preference) {
  const store::SampleAssets a = store.GetAssets(name);
  const auto mesh = store.LatestObjectMeshVersion(name);
  const int version = mesh ? mesh->version : 1;
  std::int64_t pose_id = 0;
  for (const std::string& stage : stage_preference) {
    if (auto p = store.LatestPose(name, stage, version)) {
      pose_id = p->id;
      break;
    }
  }
  const auto person = store.LatestMask(name, "person");
  const auto object = store.LatestMask(name, "object");
  return fmt::format("{}|mesh:{}:{}:{}|pose:{}|person_mask:{}|object_mask:{}", a.content_hash, version,
                     mesh ? mesh->id : 0, mesh ? mesh->content_hash : std::string(), pose_id, person ? person->id : 0,
                     object ? object->id : 0);
}

SampleScene LoadSampleScene(const store::AnnotationStore& store, const std::string& name,
                            const std::vector<std::string>& stage_preference, int mesh_version) {
  SampleScene s;
  s.sample = store.GetSample(name);
  s.assets = store.GetAssets(name);
  const store::SampleAssets& a = s.assets;
  HOI_CHECK(!a.image.empty(), "{}: the sample has no image", name);
  s.photo = image::ReadRgb(store.Resolve(a.image));
  HOI_CHECK(s.photo.cols == a.image_width && s.photo.rows == a.image_height,
            "{}: {} is {}x{}, the store recorded {}x{}", name, a.image, s.photo.cols, s.photo.rows, a.image_width,
            a.image_height);
  HOI_CHECK(!a.camera.is_null(), "{}: the sample has no camera", name);
  s.camera = camera::CameraFromJson(a.camera);
  s.world_from_body.translation =
      a.smplx_params.is_null() ? Eigen::Vector3d::Zero() : body::CamTranslation(a.smplx_params, name);
  if (!a.human_mesh.empty()) s.human = mesh::ReadMesh(store.Resolve(a.human_mesh)).Transformed(s.world_from_body);
  HOI_CHECK(!a.object_mesh.empty() || store.LatestObjectMeshVersion(name), "{}: the sample has no object mesh", name);
  s.latest_mesh_version = store::LatestMeshVersion(store, name);
  ObjectVersionView v = LoadObjectVersion(store, name, mesh_version, stage_preference);
  s.mesh_version = v.version;
  s.object_canonical = std::move(v.canonical);
  s.pose = std::move(v.pose);
  s.pose_stage = std::move(v.pose_stage);
  // The one way to pick a sample's masks (edited version, refine, original): hoi/store/sample_masks.h.
  s.person_mask = store::LoadCurrentMask(store, name, a, "person");
  s.object_mask = store::LoadCurrentMask(store, name, a, "object");
  s.object_canvas = store::LoadCurrentMaskCanvas(store, name, a, "object");
  s.object_mask_version = s.object_canvas.version;
  if (s.person_mask.empty()) s.person_mask = cv::Mat::zeros(s.photo.size(), CV_8UC1);
  if (s.object_mask.empty()) s.object_mask = cv::Mat::zeros(s.photo.size(), CV_8UC1);
  return s;
}

}  // namespace hoi::gui
