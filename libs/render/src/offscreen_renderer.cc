#include "hoi/render/offscreen_renderer.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkIdTypeArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "hoi/core/error.h"

namespace hoi::render {

namespace {

vtkSmartPointer<vtkPoints> MakePoints(const geometry::Points& v) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(v.rows());
  for (Eigen::Index i = 0; i < v.rows(); ++i) points->SetPoint(i, v(i, 0), v(i, 1), v(i, 2));
  return points;
}

vtkSmartPointer<vtkUnsignedCharArray> MakeColors(const mesh::Colors& c) {
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetName("rgb");
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(c.rows());
  unsigned char* out = colors->GetPointer(0);
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      out[3 * i + k] = static_cast<unsigned char>(std::clamp(c(i, k), 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
  return colors;
}

}  // namespace

struct OffscreenRenderer::Impl {
  struct Slot {
    vtkSmartPointer<vtkPolyData> poly;
    vtkSmartPointer<vtkPolyDataNormals> normals;
    vtkSmartPointer<vtkPolyDataMapper> mapper;
    vtkSmartPointer<vtkActor> actor;
    int num_vertices = 0;
  };
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderer> renderer;
  std::vector<Slot> slots;

  Slot& At(int slot) {
    HOI_CHECK(slot >= 0 && slot < static_cast<int>(slots.size()), "render: no slot {} ({} slots)", slot, slots.size());
    return slots[slot];
  }
};

OffscreenRenderer::OffscreenRenderer() : impl_(std::make_unique<Impl>()) {
  impl_->window = vtkSmartPointer<vtkRenderWindow>::New();
  impl_->window->SetOffScreenRendering(1);
  impl_->window->SetMultiSamples(0);
  impl_->window->SetSize(64, 64);
  impl_->renderer = vtkSmartPointer<vtkRenderer>::New();
  impl_->renderer->SetBackground(0.16, 0.16, 0.16);
  impl_->window->AddRenderer(impl_->renderer);
}

OffscreenRenderer::~OffscreenRenderer() = default;

int OffscreenRenderer::AddMesh(const mesh::TriangleMesh& mesh, const cv::Vec3b& rgb) {
  Impl::Slot s;
  s.num_vertices = mesh.NumVertices();
  s.poly = vtkSmartPointer<vtkPolyData>::New();
  s.poly->SetPoints(MakePoints(mesh.vertices));
  vtkNew<vtkCellArray> cells;
  vtkNew<vtkIdTypeArray> offsets, conn;
  offsets->SetNumberOfValues(mesh.NumFaces() + 1);
  conn->SetNumberOfValues(3 * static_cast<vtkIdType>(mesh.NumFaces()));
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    offsets->SetValue(f, 3 * static_cast<vtkIdType>(f));
    for (int k = 0; k < 3; ++k) {
      const int vi = mesh.faces(f, k);
      HOI_CHECK(vi >= 0 && vi < s.num_vertices, "render: face {} indexes vertex {} of {}", f, vi, s.num_vertices);
      conn->SetValue(3 * static_cast<vtkIdType>(f) + k, vi);
    }
  }
  offsets->SetValue(mesh.NumFaces(), 3 * static_cast<vtkIdType>(mesh.NumFaces()));
  cells->SetData(offsets, conn);
  s.poly->SetPolys(cells);
  s.normals = vtkSmartPointer<vtkPolyDataNormals>::New();
  s.normals->SetInputData(s.poly);
  s.normals->SplittingOff();
  s.normals->ConsistencyOff();
  s.normals->AutoOrientNormalsOff();
  s.mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  s.mapper->SetInputConnection(s.normals->GetOutputPort());
  s.actor = vtkSmartPointer<vtkActor>::New();
  s.actor->SetMapper(s.mapper);
  s.actor->GetProperty()->SetAmbient(0.25);
  s.actor->GetProperty()->SetDiffuse(0.8);
  s.actor->GetProperty()->SetSpecular(0.0);
  impl_->renderer->AddActor(s.actor);
  impl_->slots.push_back(s);
  const int id = static_cast<int>(impl_->slots.size()) - 1;
  if (mesh.HasColors()) {
    SetColors(id, mesh.colors);
  } else {
    SetUniformColor(id, rgb);
  }
  return id;
}

void OffscreenRenderer::SetVertices(int slot, const geometry::Points& v) {
  Impl::Slot& s = impl_->At(slot);
  HOI_CHECK(v.rows() == s.num_vertices, "render: slot {} has {} vertices, got {}", slot, s.num_vertices, v.rows());
  vtkPoints* points = s.poly->GetPoints();
  for (Eigen::Index i = 0; i < v.rows(); ++i) points->SetPoint(i, v(i, 0), v(i, 1), v(i, 2));
  points->Modified();
  s.poly->Modified();
}

void OffscreenRenderer::SetColors(int slot, const mesh::Colors& colors) {
  Impl::Slot& s = impl_->At(slot);
  HOI_CHECK(colors.rows() == s.num_vertices, "render: slot {} has {} vertices, got {} colours", slot, s.num_vertices,
            colors.rows());
  s.poly->GetPointData()->SetScalars(MakeColors(colors));
  s.poly->Modified();
  s.mapper->ScalarVisibilityOn();
  s.mapper->SetScalarModeToUsePointData();
  s.mapper->SetColorModeToDirectScalars();
  s.actor->GetProperty()->SetColor(1, 1, 1);
}

void OffscreenRenderer::SetUniformColor(int slot, const cv::Vec3b& rgb) {
  Impl::Slot& s = impl_->At(slot);
  s.mapper->ScalarVisibilityOff();
  s.actor->GetProperty()->SetColor(rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
}

void OffscreenRenderer::SetTransform(int slot, const geometry::Sim3& t) {
  Impl::Slot& s = impl_->At(slot);
  vtkNew<vtkMatrix4x4> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m->SetElement(r, c, t.scale * t.rotation(r, c));
    m->SetElement(r, 3, t.translation(r));
  }
  s.actor->SetUserMatrix(m);
}

void OffscreenRenderer::SetVisible(int slot, bool visible) { impl_->At(slot).actor->SetVisibility(visible ? 1 : 0); }

void OffscreenRenderer::SetOpacity(int slot, double opacity) {
  impl_->At(slot).actor->GetProperty()->SetOpacity(std::clamp(opacity, 0.0, 1.0));
}

void OffscreenRenderer::SetWireframe(int slot, bool wireframe) {
  vtkProperty* p = impl_->At(slot).actor->GetProperty();
  if (wireframe) {
    p->SetRepresentationToWireframe();
  } else {
    p->SetRepresentationToSurface();
  }
}

void OffscreenRenderer::Clear() {
  impl_->renderer->RemoveAllViewProps();
  impl_->slots.clear();
}

int OffscreenRenderer::NumSlots() const { return static_cast<int>(impl_->slots.size()); }

void OffscreenRenderer::SetBackground(const cv::Vec3b& rgb) {
  impl_->renderer->SetBackground(rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
}

cv::Mat OffscreenRenderer::Render(const camera::PinholeCamera& cam) {
  HOI_CHECK(cam.width > 0 && cam.height > 0 && cam.fy > 0, "render: invalid camera {}x{} fy {}", cam.width, cam.height,
            cam.fy);
  int* size = impl_->window->GetSize();
  if (size[0] != cam.width || size[1] != cam.height) impl_->window->SetSize(cam.width, cam.height);

  // Camera centre C = −Rᵀt; viewing direction Rᵀ(0,0,1); image-up = −Rᵀ(0,1,0).
  const Eigen::Matrix3d& r = cam.cam_from_world_rotation;
  const Eigen::Vector3d c = -r.transpose() * cam.cam_from_world_translation;
  const Eigen::Vector3d forward = r.transpose().col(2);
  const Eigen::Vector3d up = -r.transpose().col(1);
  vtkCamera* vc = impl_->renderer->GetActiveCamera();
  vc->SetPosition(c.x(), c.y(), c.z());
  vc->SetFocalPoint(c.x() + forward.x(), c.y() + forward.y(), c.z() + forward.z());
  vc->SetViewUp(up.x(), up.y(), up.z());
  vc->SetViewAngle(2.0 * std::atan(0.5 * cam.height / cam.fy) * 180.0 / M_PI);
  // VTK's frustum spans (WindowCenter ± 1)·half-width, so the optical axis lands at
  // normalised-device −WindowCenter; we want it at the pixel (cx, cy) (y down, centres at
  // integers): ndc = (2(cx+½)/w − 1, 1 − 2(cy+½)/h).
  const double ndc_x = 2.0 * (cam.cx + 0.5) / cam.width - 1.0;
  const double ndc_y = 1.0 - 2.0 * (cam.cy + 0.5) / cam.height;
  vc->SetWindowCenter(-ndc_x, -ndc_y);
  impl_->renderer->ResetCameraClippingRange();
  // Tight near plane for depth precision: clip range from the visible bounds.
  double range[2];
  vc->GetClippingRange(range);
  vc->SetClippingRange(std::max(range[0], 1e-3), std::max(range[1], range[0] + 1e-3));

  impl_->window->Render();
  vtkNew<vtkUnsignedCharArray> rgb;
  impl_->window->GetPixelData(0, 0, cam.width - 1, cam.height - 1, 1, rgb, 0);
  HOI_CHECK(rgb->GetNumberOfTuples() == static_cast<vtkIdType>(cam.width) * cam.height,
            "render: read {} pixels, expected {}x{}", rgb->GetNumberOfTuples(), cam.width, cam.height);
  cv::Mat bottom_up(cam.height, cam.width, CV_8UC3, rgb->GetPointer(0));
  cv::Mat out;
  cv::flip(bottom_up, out, 0);
  return out;
}

std::vector<cv::Mat> RenderSixViews(OffscreenRenderer& renderer, const mesh::TriangleMesh& mesh, int size) {
  renderer.Clear();
  renderer.AddMesh(mesh);
  const camera::Bounds b = camera::MeshBounds({&mesh});
  std::vector<cv::Mat> out;
  for (int v = 0; v < 6; ++v)
    out.push_back(renderer.Render(camera::SixViewCamera(static_cast<camera::SixView>(v), b, size)));
  return out;
}

cv::Mat TileImages(const std::vector<cv::Mat>& images, int cols, int gap, const cv::Vec3b& bg) {
  HOI_CHECK(!images.empty() && cols > 0, "TileImages: no images");
  const int w = images[0].cols, h = images[0].rows;
  const int n = static_cast<int>(images.size());
  const int rows = (n + cols - 1) / cols;
  cv::Mat out(rows * h + (rows - 1) * gap, cols * w + (cols - 1) * gap, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  for (int i = 0; i < n; ++i) {
    HOI_CHECK(images[i].cols == w && images[i].rows == h && images[i].type() == CV_8UC3,
              "TileImages: image {} is {}x{}, expected {}x{} RGB", i, images[i].cols, images[i].rows, w, h);
    images[i].copyTo(out(cv::Rect((i % cols) * (w + gap), (i / cols) * (h + gap), w, h)));
  }
  return out;
}

}  // namespace hoi::render
