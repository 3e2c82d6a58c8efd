#pragma once
// The 34-part contact picker: the posed human coloured by part in an orbit view (hover names
// and highlights a part, a click toggles it) and a synced list of checkboxes. Picking reads
// the face-id buffer of hoi::camera::Rasterize for the view's exact camera. A click anywhere on
// a list row (or Space on it) toggles that part, so parts can be picked from the list alone.

#include <QLabel>
#include <QListWidget>
#include <QWidget>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "hoi/gui/orbit_view.h"
#include "hoi/mesh/triangle_mesh.h"

namespace hoi::gui {

// Display colours of the 34 parts (RGB): body_parts.json of the resource folder
// (hoi::ResourcePath: <prefix>/share/hoikit when installed) when readable, else a deterministic
// palette (with a warning naming the folders searched).
std::vector<cv::Vec3b> PartColors();

class PartPicker : public QWidget {
  Q_OBJECT
 public:
  explicit PartPicker(QWidget* parent = nullptr);
  ~PartPicker() override;
  // The posed human (world/camera frame, metres) and the part id (0..33) of every vertex.
  void SetBody(const mesh::TriangleMesh& human, const Eigen::VectorXi& part_of_vertex);
  bool has_body() const { return part_of_face_.size() > 0; }
  // No body and nothing checked (the view goes blank): a sample whose body has no part map
  // must not show the previous sample's body and parts.
  void Clear();
  // Sets the checked parts without emitting selectionChanged.
  void SetSelected(const std::vector<int>& parts);
  std::vector<int> Selected() const;  // sorted
  void Toggle(int part);              // emits selectionChanged
  int hovered_part() const { return hovered_; }
  // Part under a view pixel (-1: background); uses the face-id buffer of the last render.
  int PartAtPixel(const QPoint& pixel) const;
  // Face under a view pixel (-1: background).
  int FaceAtPixel(const QPoint& pixel) const;
  OrbitView* view() const { return view_; }
  QListWidget* list() const { return list_; }

 signals:
  void selectionChanged(const std::vector<int>& parts);
  void partHovered(int part);

 private:
  cv::Mat RenderBody(const camera::PinholeCamera& camera);
  void UpdateColors();
  void OnHover(const QPoint& pixel);
  void OnClick(const QPoint& pixel);

  OrbitView* view_;
  QListWidget* list_;
  QLabel* hover_label_;
  std::unique_ptr<render::OffscreenRenderer> renderer_;
  mesh::TriangleMesh human_;
  Eigen::VectorXi part_of_vertex_, part_of_face_;
  std::vector<cv::Vec3b> colors_;
  std::vector<bool> selected_;
  int hovered_ = -1;
  cv::Mat face_id_;  // CV_32SC1 for face_id_camera_ (the last render's camera)
  std::optional<camera::PinholeCamera> face_id_camera_;
  bool updating_list_ = false;
  int checked_by_click_ = -1;  // the row whose check box the current click toggled
};

}  // namespace hoi::gui
