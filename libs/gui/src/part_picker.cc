#include "hoi/gui/part_picker.h"

#include <QHBoxLayout>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "hoi/body/part_map.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/log.h"
#include "hoi/core/version.h"

namespace hoi::gui {

namespace {

cv::Vec3b HsvToRgb(double h, double s, double v) {
  const double c = v * s, x = c * (1 - std::fabs(std::fmod(h / 60.0, 2) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  if (h < 60)
    r = c, g = x;
  else if (h < 120)
    r = x, g = c;
  else if (h < 180)
    g = c, b = x;
  else if (h < 240)
    g = x, b = c;
  else if (h < 300)
    r = x, b = c;
  else
    r = c, b = x;
  return cv::Vec3b(static_cast<uchar>((r + m) * 255), static_cast<uchar>((g + m) * 255),
                   static_cast<uchar>((b + m) * 255));
}

// Colours from resources/body_parts.json: an array (or {"parts": array}) of objects with a
// "name" or "id" and a "color"/"colour"/"rgb" of three 0–255 numbers.
bool ReadPartColors(const std::filesystem::path& path, std::vector<cv::Vec3b>& out) {
  if (!std::filesystem::exists(path)) return false;
  try {
    const nlohmann::json j = ReadJsonFile(path);
    const nlohmann::json& parts = j.is_array() ? j : j.at("parts");
    for (const auto& p : parts) {
      int id = -1;
      if (p.contains("id")) id = p.at("id").get<int>();
      if (id < 0 && p.contains("name")) id = body::PartId(p.at("name").get<std::string>());
      const char* keys[] = {"color", "colour", "rgb"};
      for (const char* k : keys) {
        if (id >= 0 && id < body::kNumParts && p.contains(k) && p.at(k).size() == 3) {
          const auto& c = p.at(k);
          double r = c[0].get<double>(), g = c[1].get<double>(), b = c[2].get<double>();
          if (r <= 1 && g <= 1 && b <= 1) r *= 255, g *= 255, b *= 255;
          out[id] = cv::Vec3b(static_cast<uchar>(r), static_cast<uchar>(g), static_cast<uchar>(b));
          break;
        }
      }
    }
    return true;
  } catch (const std::exception& e) {
    spdlog::warn("part colours: {}: {}; using the built-in palette", path.string(), e.what());
    return false;
  }
}

}  // namespace

std::vector<cv::Vec3b> PartColors() {
  std::vector<cv::Vec3b> colors(body::kNumParts);
  for (int i = 0; i < body::kNumParts; ++i) {
    colors[i] = HsvToRgb(std::fmod(i * 137.508, 360.0), 0.55 + 0.3 * (i % 2), 0.95 - 0.15 * (i % 3));
  }
  try {
    ReadPartColors(ResourcePath("body_parts.json"), colors);
  } catch (const Error& e) {
    spdlog::warn("part colours: {}; using the built-in palette", e.what());
  }
  return colors;
}

PartPicker::PartPicker(QWidget* parent) : QWidget(parent) {
  view_ = new OrbitView(this);
  list_ = new QListWidget(this);
  hover_label_ = new QLabel(tr("hover a body part"), this);
  hover_label_->setMinimumWidth(160);
  colors_ = PartColors();
  selected_.assign(body::kNumParts, false);
  const std::vector<std::string>& names = body::PartNames();
  for (int i = 0; i < body::kNumParts; ++i) {
    auto* item = new QListWidgetItem(QString::fromStdString(names[i]), list_);
    item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsUserCheckable | Qt::ItemIsSelectable);
    item->setCheckState(Qt::Unchecked);
    QPixmap swatch(12, 12);
    swatch.fill(QColor(colors_[i][0], colors_[i][1], colors_[i][2]));
    item->setIcon(QIcon(swatch));
  }
  list_->setMaximumWidth(200);
  // Clicked, never focused: the window's keys (PageDown: next sample, …) stay the window's
  // after a part is picked in the list, instead of scrolling it.
  list_->setFocusPolicy(Qt::NoFocus);
  auto* side = new QVBoxLayout;
  side->addWidget(hover_label_);
  side->addWidget(list_, 1);
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(view_, 1);
  layout->addLayout(side);
  connect(list_, &QListWidget::itemChanged, this, [this](QListWidgetItem* item) {
    if (updating_list_) return;
    const int part = list_->row(item);
    const bool on = item->checkState() == Qt::Checked;
    if (selected_[part] == on) return;
    checked_by_click_ = part;
    selected_[part] = on;
    UpdateColors();
    view_->Refresh();
    emit selectionChanged(Selected());
  });
  // A click on the row's name toggles it too (a click on its check box already did).
  connect(list_, &QListWidget::itemPressed, this, [this] { checked_by_click_ = -1; });
  connect(list_, &QListWidget::itemClicked, this, [this](QListWidgetItem* item) {
    const int part = list_->row(item);
    const bool toggled = checked_by_click_ == part;
    checked_by_click_ = -1;
    if (!toggled && has_body()) Toggle(part);
  });
  connect(view_, &OrbitView::hovered, this, &PartPicker::OnHover);
  connect(view_, &OrbitView::clicked, this, &PartPicker::OnClick);
  connect(view_, &OrbitView::left, this, [this] { OnHover(QPoint(-1, -1)); });
}

PartPicker::~PartPicker() = default;

void PartPicker::SetBody(const mesh::TriangleMesh& human, const Eigen::VectorXi& part_of_vertex) {
  HOI_CHECK(part_of_vertex.size() == human.NumVertices(), "PartPicker: part map has {} vertices, the human mesh {}",
            part_of_vertex.size(), human.NumVertices());
  human_ = human;
  human_.colors.resize(0, 3);
  part_of_vertex_ = part_of_vertex;
  part_of_face_.resize(human.NumFaces());
  for (int f = 0; f < human.NumFaces(); ++f) {
    const int a = part_of_vertex(human.faces(f, 0)), b = part_of_vertex(human.faces(f, 1)),
              c = part_of_vertex(human.faces(f, 2));
    part_of_face_(f) = (b == c) ? b : a;  // majority of the three corners
  }
  if (!renderer_) renderer_ = std::make_unique<render::OffscreenRenderer>();
  renderer_->Clear();
  renderer_->SetBackground({45, 45, 50});
  renderer_->AddMesh(human_);
  face_id_.release();  // a new body: new face ids
  face_id_camera_.reset();
  hovered_ = -1;
  UpdateColors();
  view_->SetRenderFunction([this](const camera::PinholeCamera& cam) { return RenderBody(cam); });
  view_->Frame(camera::MeshBounds({&human_}));
}

void PartPicker::Clear() {
  human_ = mesh::TriangleMesh();
  part_of_vertex_.resize(0);
  part_of_face_.resize(0);
  face_id_.release();
  face_id_camera_.reset();
  hovered_ = -1;
  hover_label_->setText(tr("no body"));
  SetSelected({});
  if (renderer_) renderer_->Clear();
  view_->SetRenderFunction(
      [](const camera::PinholeCamera& cam) { return cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar(45, 45, 50)); });
}

namespace {

bool SameCamera(const camera::PinholeCamera& a, const camera::PinholeCamera& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
         a.cam_from_world_rotation == b.cam_from_world_rotation &&
         a.cam_from_world_translation == b.cam_from_world_translation;
}

}  // namespace

cv::Mat PartPicker::RenderBody(const camera::PinholeCamera& cam) {
  cv::Mat image = renderer_->Render(cam);
  // Face ids for picking, for exactly this camera; a hover or click only recolours, so the
  // ids of the same camera are kept.
  if (face_id_.empty() || !face_id_camera_ || !SameCamera(*face_id_camera_, cam)) {
    camera::RasterOptions options;
    options.num_threads = 1;
    face_id_ = camera::Rasterize(cam, human_, options).face_id;
    face_id_camera_ = cam;
  }
  return image;
}

void PartPicker::UpdateColors() {
  if (!renderer_ || part_of_vertex_.size() == 0) return;
  mesh::Colors c(part_of_vertex_.size(), 3);
  for (Eigen::Index v = 0; v < part_of_vertex_.size(); ++v) {
    const int p = part_of_vertex_(v);
    cv::Vec3f rgb(colors_[p][0], colors_[p][1], colors_[p][2]);
    if (!selected_[p]) rgb = 0.45f * rgb + 0.55f * cv::Vec3f(150, 150, 150);  // unselected: muted
    if (p == hovered_) rgb = 0.5f * rgb + 0.5f * cv::Vec3f(255, 255, 255);    // hovered: light
    for (int k = 0; k < 3; ++k) c(v, k) = rgb[k] / 255.0f;
  }
  renderer_->SetColors(0, c);
}

int PartPicker::FaceAtPixel(const QPoint& px) const {
  if (face_id_.empty() || px.x() < 0 || px.y() < 0 || px.x() >= face_id_.cols || px.y() >= face_id_.rows) return -1;
  return face_id_.at<int>(px.y(), px.x());
}

int PartPicker::PartAtPixel(const QPoint& px) const {
  const int f = FaceAtPixel(px);
  return f < 0 ? -1 : part_of_face_(f);
}

void PartPicker::OnHover(const QPoint& px) {
  const int part = PartAtPixel(px);
  if (part != hovered_) {
    hovered_ = part;
    hover_label_->setText(part < 0 ? tr("hover a body part")
                                   : QString::fromStdString(body::PartNames()[part]) +
                                         (selected_[part] ? tr(" (in contact)") : QString()));
    UpdateColors();
    view_->Refresh();
    emit partHovered(part);
  }
}

void PartPicker::OnClick(const QPoint& px) {
  const int part = PartAtPixel(px);
  if (part >= 0) Toggle(part);
}

void PartPicker::Toggle(int part) {
  HOI_CHECK(part >= 0 && part < body::kNumParts, "PartPicker: no part {}", part);
  selected_[part] = !selected_[part];
  updating_list_ = true;
  list_->item(part)->setCheckState(selected_[part] ? Qt::Checked : Qt::Unchecked);
  updating_list_ = false;
  UpdateColors();
  view_->Refresh();
  emit selectionChanged(Selected());
}

void PartPicker::SetSelected(const std::vector<int>& parts) {
  selected_.assign(body::kNumParts, false);
  for (int p : parts)
    if (p >= 0 && p < body::kNumParts) selected_[p] = true;
  updating_list_ = true;
  for (int i = 0; i < body::kNumParts; ++i) list_->item(i)->setCheckState(selected_[i] ? Qt::Checked : Qt::Unchecked);
  updating_list_ = false;
  UpdateColors();
  view_->Refresh();
}

std::vector<int> PartPicker::Selected() const {
  std::vector<int> out;
  for (int i = 0; i < body::kNumParts; ++i)
    if (selected_[i]) out.push_back(i);
  return out;
}

}  // namespace hoi::gui
