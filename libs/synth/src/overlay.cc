#include "hoi/synth/overlay.h"

#include <opencv2/imgproc.hpp>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/dataset_layout.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/image/image.h"

namespace hoi::synth {

cv::Vec3b ParseColor(const std::string& text) {
  std::string t = text;
  if (!t.empty() && t[0] == '#') t = t.substr(1);
  HOI_CHECK(t.size() == 6 && t.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos,
            "colour '{}' is not #rrggbb", text);
  const unsigned long v = std::stoul(t, nullptr, 16);
  return cv::Vec3b(static_cast<uchar>((v >> 16) & 255), static_cast<uchar>((v >> 8) & 255),
                   static_cast<uchar>(v & 255));
}

cv::Mat DrawOverlay(const cv::Mat& photo, const camera::PinholeCamera& cam, const std::vector<OverlayLayer>& layers) {
  HOI_CHECK(photo.type() == CV_8UC3 && photo.cols == cam.width && photo.rows == cam.height,
            "overlay: the photo ({}x{}) must be RGB of the camera size {}x{}", photo.cols, photo.rows, cam.width,
            cam.height);
  cv::Mat out = photo.clone();
  for (const auto& layer : layers) {
    const camera::RasterBuffers buf = camera::Rasterize(cam, layer.mesh_in_world);
    cv::Mat fill(out.size(), CV_8UC3, cv::Scalar(layer.rgb[0], layer.rgb[1], layer.rgb[2]));
    cv::Mat blended;
    cv::addWeighted(out, 1.0 - layer.tint, fill, layer.tint, 0.0, blended);
    blended.copyTo(out, buf.silhouette);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(buf.silhouette.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(out, contours, -1, cv::Scalar(layer.rgb[0], layer.rgb[1], layer.rgb[2]), 1, cv::LINE_8);
  }
  int y = 16;
  for (const auto& layer : layers) {
    if (layer.label.empty()) continue;
    cv::rectangle(out, cv::Rect(6, y - 10, 12, 12), cv::Scalar(layer.rgb[0], layer.rgb[1], layer.rgb[2]), cv::FILLED);
    cv::putText(out, layer.label, cv::Point(23, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(out, layer.label, cv::Point(23, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    y += 18;
  }
  return out;
}

void WriteSampleOverlay(const std::filesystem::path& sample_dir, const std::vector<std::filesystem::path>& mesh_paths,
                        const std::vector<std::string>& colors, const std::vector<std::string>& labels,
                        const std::filesystem::path& out) {
  std::filesystem::path image_path = sample_dir / DatasetLayout::kImage;  // named in the error when none is there
  for (const char* name : DatasetLayout::kImageNames) {
    if (std::filesystem::exists(sample_dir / name)) {
      image_path = sample_dir / name;
      break;
    }
  }
  const cv::Mat photo = image::ReadRgb(image_path);
  const std::filesystem::path extrinsic = sample_dir / DatasetLayout::kExtrinsic;
  const camera::PinholeCamera cam = camera::CameraFromCalibration(
      sample_dir / DatasetLayout::kCalibration,
      std::filesystem::exists(extrinsic) ? extrinsic : std::filesystem::path(), photo.cols, photo.rows);
  const std::filesystem::path params = sample_dir / DatasetLayout::kSmplxParameters;
  const Eigen::Vector3d cam_trans = body::CamTranslation(ReadJsonFile(params), params.string());
  std::vector<OverlayLayer> layers;
  for (size_t i = 0; i < mesh_paths.size(); ++i) {
    OverlayLayer l;
    l.mesh_in_world = mesh::ReadMesh(mesh_paths[i]).Transformed({Eigen::Matrix3d::Identity(), cam_trans, 1.0});
    l.rgb = i < colors.size() ? ParseColor(colors[i]) : cv::Vec3b(255, 0, 0);
    l.label = i < labels.size() ? labels[i] : mesh_paths[i].filename().string();
    layers.push_back(std::move(l));
  }
  image::WriteImage(out, DrawOverlay(photo, cam, layers));
}

}  // namespace hoi::synth
