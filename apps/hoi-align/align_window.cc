#include "align_window.h"

#include <QCloseEvent>
#include <QElapsedTimer>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QGuiApplication>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QMenuBar>
#include <QMessageBox>
#include <QMouseEvent>
#include <QPushButton>
#include <QScreen>
#include <QScrollArea>
#include <QStatusBar>
#include <QTime>
#include <QVBoxLayout>
#include <algorithm>
#include <any>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/log.h"
#include "hoi/core/thread_pool.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/gui/annotation_window.h"
#include "hoi/gui/queue_scorer.h"
#include "hoi/gui/review_panel.h"
#include "hoi/gui/scene_prefetcher.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"
#include "hoi/splat/hoi_optimizer.h"

namespace hoi::align {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTask = "align";
constexpr const char* kReviewTask = "align-review";  // the reviewers' leases
// Which stage's pose a sample opens with (and the queue's ordering figure is computed for).
// `input`: a new object mesh version that import-object placed and hoi-coarse has not yet.
const std::vector<std::string>& StagePreference() {
  static const std::vector<std::string> stages = {store::kStageFine, store::kStageOptimized, store::kStageCoarse,
                                                  store::kStageBlender, store::kStageInput};
  return stages;
}
constexpr double kTintAlpha = 0.45;  // silhouette tint opacity over the photo
QString Q(const std::string& s) { return QString::fromStdString(s); }

// Forwards left-button drags on a novel view: begin, each move (from, to in widget pixels),
// end.
class DragFilter : public QObject {
 public:
  DragFilter(QObject* parent, std::function<void()> begin, std::function<void(const QPointF&, const QPointF&)> move,
             std::function<void()> end)
      : QObject(parent), begin_(std::move(begin)), move_(std::move(move)), end_(std::move(end)) {}
  bool eventFilter(QObject*, QEvent* e) override {
    if (e->type() == QEvent::MouseButtonPress && static_cast<QMouseEvent*>(e)->button() == Qt::LeftButton) {
      last_ = static_cast<QMouseEvent*>(e)->position();
      down_ = true;
      begin_();
      return true;
    }
    if (e->type() == QEvent::MouseMove && down_) {
      const QPointF p = static_cast<QMouseEvent*>(e)->position();
      move_(last_, p);
      last_ = p;
      return true;
    }
    if (e->type() == QEvent::MouseButtonRelease && down_ && static_cast<QMouseEvent*>(e)->button() == Qt::LeftButton) {
      down_ = false;
      end_();
      return true;
    }
    return false;
  }

 private:
  std::function<void()> begin_;
  std::function<void(const QPointF&, const QPointF&)> move_;
  std::function<void()> end_;
  QPointF last_;
  bool down_ = false;
};

Eigen::Vector3d Axis(int i) { return Eigen::Vector3d::Unit(i); }

// The pixel rectangle (clipped to the image) that holds every pixel centre the projection of
// `vertices_in_world` can cover, grown by `margin` pixels; nothing when a vertex lies at or
// behind the rasterizer's near plane (clipped triangles are not bounded by their vertices).
std::optional<cv::Rect> ProjectedBounds(const camera::PinholeCamera& cam, const geometry::Points& vertices_in_world,
                                        int margin) {
  const geometry::Points x = cam.ToCamera(vertices_in_world);
  if (x.rows() == 0) return cv::Rect();
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    if (!(x(i, 2) > camera::kNearPlaneZ)) return std::nullopt;
    const double u = cam.fx * x(i, 0) / x(i, 2) + cam.cx, v = cam.fy * x(i, 1) / x(i, 2) + cam.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  if (!std::isfinite(u0) || !std::isfinite(u1) || !std::isfinite(v0) || !std::isfinite(v1)) return std::nullopt;
  const double kMax = 1e7;  // far outside any image: clamp before converting to int
  const int x0 = static_cast<int>(std::floor(std::clamp(u0, -kMax, kMax))) - margin;
  const int y0 = static_cast<int>(std::floor(std::clamp(v0, -kMax, kMax))) - margin;
  const int x1 = static_cast<int>(std::ceil(std::clamp(u1, -kMax, kMax))) + margin;
  const int y1 = static_cast<int>(std::ceil(std::clamp(v1, -kMax, kMax))) + margin;
  return cv::Rect(cv::Point(x0, y0), cv::Point(x1 + 1, y1 + 1)) & cv::Rect(0, 0, cam.width, cam.height);
}

// `cam` restricted to the pixel rectangle `roi` (same projection, shifted by whole pixels).
camera::PinholeCamera Cropped(const camera::PinholeCamera& cam, const cv::Rect& roi) {
  camera::PinholeCamera c = cam;
  c.cx -= roi.x;
  c.cy -= roi.y;
  c.width = roi.width;
  c.height = roi.height;
  return c;
}

// The object's silhouette (photo size), rasterized only over its projected bounding box (the
// same pixel centres, the principal point shifted by whole pixels; only a centre lying within
// rounding error, about 1e-12 px, of an edge could be decided differently from a whole-photo
// rasterization), then placed in a photo-sized mask.
cv::Mat ObjectSilhouette(const camera::PinholeCamera& cam, const mesh::TriangleMesh& obj) {
  camera::RasterOptions ro;
  ro.num_threads = 0;
  ro.compute_barycentric = false;  // the silhouette is all the IoU needs
  const std::optional<cv::Rect> roi = ProjectedBounds(cam, obj.vertices, 1);
  if (!roi) return camera::Rasterize(cam, obj, ro).silhouette;
  cv::Mat silhouette = cv::Mat::zeros(cam.height, cam.width, CV_8UC1);
  if (roi->area() > 0) camera::Rasterize(Cropped(cam, *roi), obj, ro).silhouette.copyTo(silhouette(*roi));
  return silhouette;
}

cv::Mat HumanSilhouette(const gui::SampleScene& sc) {
  return sc.human.NumVertices() ? camera::Rasterize(sc.camera, sc.human).silhouette
                                : cv::Mat::zeros(sc.photo.size(), CV_8UC1);
}

// The queue's ordering figure: human+object IoU of the starting pose, computed as the readout
// computes it (the list shows what the readout shows on opening).
double StartIoU(const store::AnnotationStore& store, const std::string& sample) {
  const gui::SampleScene sc = gui::LoadSampleScene(store, sample, StagePreference());
  return metrics::ProjectionIoUFromSilhouettes(HumanSilhouette(sc),
                                               ObjectSilhouette(sc.camera, sc.ObjectInWorld(sc.ObjectPose())),
                                               sc.person_mask, sc.object_mask)
      .human_object;
}

}  // namespace

AlignWindow::AlignWindow(const AlignOptions& options, QWidget* parent)
    : QMainWindow(parent),
      options_(options),
      decimation_cache_(gui::DecimationCache::ForStore(options.store)),
      store_(gui::OpenStoreForAnnotator(options_.store, options_.annotator, "hoi-align")),
      part_maps_(store_.get(), options_.part_map, options_.smplx_model, QStringLiteral("hoi-align")) {
  renderer_ = std::make_unique<render::OffscreenRenderer>();
  renderer_->SetBackground({45, 45, 50});
  deferred_timer_.setSingleShot(true);
  deferred_timer_.setInterval(0);
  connect(&deferred_timer_, &QTimer::timeout, this, [this] { DeferredUpdate(); });
  autosave_timer_.setSingleShot(true);
  connect(&autosave_timer_, &QTimer::timeout, this, [this] { WriteDraft(); });
  prefetcher_ = new gui::ScenePrefetcher(
      options_.store, StagePreference(),
      [o = options_, c = decimation_cache_](const gui::SampleScene& sc) { return Prepare(sc, o, c); }, this);
  scorer_ = new gui::QueueScorer(
      options_.store, kTask,
      [](const store::AnnotationStore& st, const std::string& s) { return gui::SceneBasis(st, s, StagePreference()); },
      StartIoU, this);
  connect(scorer_, &gui::QueueScorer::scored, this, &AlignWindow::OnScored);
  connect(scorer_, &gui::QueueScorer::progress, this, &AlignWindow::OnScoringProgress);
  BuildUi();
  BindShortcuts();
  setWindowTitle(
      QStringLiteral("hoi-align — %1 — %2").arg(Q(options_.store.filename().string()), Q(options_.annotator)));
  // The figures kept from earlier launches order the queue at once; the scorer checks them
  // against the store and computes the missing and stale ones in the background.
  for (const auto& [name, score] : store_->QueueScores(kTask)) iou_cache_[name] = score.value;
  queue_->Reload();
  StartScoring();
}

AlignWindow::~AlignWindow() {
  StopRefine();  // the worker uses the scene
  // The pose in progress goes to the draft before anything closes.
  if (draft_dirty_) WriteDraft();
  // Release the lease while the store is still open (children die after the members).
  gui::CloseQueueQuietly(queue_);
}

void AlignWindow::closeEvent(QCloseEvent* event) {
  StopRefine();
  FlushUpdates();
  QMainWindow::closeEvent(event);
}

void AlignWindow::BuildUi() {
  // A reviewer's leases are of their own task: reviewing never blocks an annotator.
  queue_ = gui::MakeDockedQueue(
      this, store_.get(), options_.review ? kReviewTask : kTask, Q(options_.annotator), options_.lease,
      [this](const std::vector<store::Sample>& s) { return StatesOf(s); },
      tr("Samples (lowest human+object IoU first)"));
  if (!options_.all_samples) {
    store::SampleFilter f;
    f.passed_filtering = true;
    queue_->SetBaseFilter(f);
  }
  queue_->SetOrder([this](std::vector<store::Sample>& s) { OrderQueue(s); });
  // Each row's figure, as the readout writes it (the latest figures: background scores, saves).
  queue_->SetRowNote([this](const std::string& sample) {
    const auto it = iou_cache_.find(sample);
    return it == iou_cache_.end() ? QString() : tr("human+obj IoU %1").arg(it->second, 0, 'f', 4);
  });
  queue_->SetReviewTask(kTask, options_.review);
  review_ = new gui::ReviewPanel(this, store_.get(), queue_, kTask, Q(options_.annotator), options_.review);
  connect(review_, &gui::ReviewPanel::message, this, [this](const QString& m) { Status(m); });
  connect(queue_, &gui::SampleQueue::sampleOpened, this, [this](const QString& n) { LoadSample(n); });
  connect(queue_, &gui::SampleQueue::sampleClosed, this, [this] { FlushUpdates(); });
  connect(queue_, &gui::SampleQueue::message, this, [this](const QString& m) { Status(m); });

  auto* central = new QWidget(this);
  setCentralWidget(central);
  main_view_ = new gui::ImageView(central);
  main_view_->SetCaption(tr("photo: human (orange), object (cyan), refined (magenta)"));
  main_view_->setMinimumSize(100, 75);
  auto* novel_row = new QHBoxLayout;
  const char* captions[] = {"side", "top", "back"};
  for (int i = 0; i < 3; ++i) {
    novel_[i] = new gui::ImageView(central);
    novel_[i]->SetCaption(tr("%1 view (drag to move the object)").arg(captions[i]));
    novel_[i]->setObjectName(QStringLiteral("novel_%1").arg(captions[i]));
    novel_[i]->setMinimumSize(40, 30);  // three in a row still fit a 640 px wide window
    novel_[i]->installEventFilter(new DragFilter(
        novel_[i], [this, i] { BeginDrag(i); }, [this, i](const QPointF& a, const QPointF& b) { DragInView(i, a, b); },
        [this, i] { EndDrag(i); }));
    novel_row->addWidget(novel_[i]);
  }
  auto* left = new QVBoxLayout;
  left->addWidget(main_view_, 3);
  left->addLayout(novel_row, 2);

  // Controls: a scrollable panel, under the readout, Save and Refine, which always stay in view
  // (the window fits 1280×720, and 640×360 at QT_SCALE_FACTOR=2).
  auto* panel = new QWidget;
  auto* controls = new QVBoxLayout(panel);
  controls->setContentsMargins(0, 0, 0, 0);
  auto* display = new QGroupBox(tr("Display"), central);
  auto* dl = new QGridLayout(display);
  show_wire_ = new QCheckBox(tr("wireframe (G)"), display);
  show_silhouette_ = new QCheckBox(tr("silhouette (T)"), display);
  show_human_ = new QCheckBox(tr("human"), display);
  show_object_ = new QCheckBox(tr("object"), display);
  for (QCheckBox* c : {show_wire_, show_silhouette_, show_human_, show_object_}) {
    c->setChecked(true);
    connect(c, &QCheckBox::toggled, this, [this] { Update(); });
  }
  dl->addWidget(show_wire_, 0, 0);
  dl->addWidget(show_silhouette_, 0, 1);
  dl->addWidget(show_human_, 1, 0);
  dl->addWidget(show_object_, 1, 1);
  controls->addWidget(display);

  auto* steps = new QGroupBox(tr("Steps"), central);
  auto* sl = new QGridLayout(steps);
  axes_ = new QComboBox(steps);
  axes_->addItems({tr("camera axes"), tr("object axes")});
  coarse_ = new QRadioButton(tr("coarse (Shift)"), steps);
  auto* fine = new QRadioButton(tr("fine"), steps);
  fine->setChecked(true);
  sl->addWidget(axes_, 0, 0, 1, 3);
  sl->addWidget(fine, 1, 0);
  sl->addWidget(coarse_, 1, 1);
  const char* op_names[] = {"translate cm", "rotate °", "scale %"};
  const double fine_defaults[] = {1, 1, 1}, coarse_defaults[] = {10, 15, 10};
  for (int i = 0; i < 3; ++i) {
    fine_steps_[i] = new QDoubleSpinBox(steps);
    coarse_steps_[i] = new QDoubleSpinBox(steps);
    for (QDoubleSpinBox* b : {fine_steps_[i], coarse_steps_[i]}) {
      b->setRange(0.01, 1000);
      b->setDecimals(2);
    }
    fine_steps_[i]->setValue(fine_defaults[i]);
    coarse_steps_[i]->setValue(coarse_defaults[i]);
    sl->addWidget(new QLabel(tr(op_names[i]), steps), 2 + i, 0);
    sl->addWidget(fine_steps_[i], 2 + i, 1);
    sl->addWidget(coarse_steps_[i], 2 + i, 2);
  }
  controls->addWidget(steps);

  auto* moves = new QGroupBox(tr("Move"), central);
  auto* ml = new QGridLayout(moves);
  const char* axis_names[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    for (int s = 0; s < 2; ++s) {
      const int sign = s ? +1 : -1;
      auto* t = new QPushButton(QStringLiteral("T %1%2").arg(sign > 0 ? "+" : "−", axis_names[a]), moves);
      auto* r = new QPushButton(QStringLiteral("R %1%2").arg(sign > 0 ? "+" : "−", axis_names[a]), moves);
      t->setObjectName(QStringLiteral("translate_%1%2").arg(sign > 0 ? "plus" : "minus", axis_names[a]));
      r->setObjectName(QStringLiteral("rotate_%1%2").arg(sign > 0 ? "plus" : "minus", axis_names[a]));
      connect(t, &QPushButton::clicked, this, [this, a, sign] { Step(Op::kTranslate, a, sign, coarse_->isChecked()); });
      connect(r, &QPushButton::clicked, this, [this, a, sign] { Step(Op::kRotate, a, sign, coarse_->isChecked()); });
      ml->addWidget(t, a, s);
      ml->addWidget(r, a, 2 + s);
    }
  }
  auto* sdown = new QPushButton(tr("scale −"), moves);
  auto* sup = new QPushButton(tr("scale +"), moves);
  connect(sdown, &QPushButton::clicked, this, [this] { Step(Op::kScale, 0, -1, coarse_->isChecked()); });
  connect(sup, &QPushButton::clicked, this, [this] { Step(Op::kScale, 0, +1, coarse_->isChecked()); });
  ml->addWidget(sdown, 3, 0, 1, 2);
  ml->addWidget(sup, 3, 2, 1, 2);
  controls->addWidget(moves);

  auto* numbers = new QGroupBox(tr("Pose (body frame)"), central);
  auto* nl = new QFormLayout(numbers);
  const char* field_names[] = {"t x (m)",          "t y (m)",          "t z (m)", "axis-angle x (°)",
                               "axis-angle y (°)", "axis-angle z (°)", "scale"};
  for (int i = 0; i < 7; ++i) {
    fields_[i] = new QDoubleSpinBox(numbers);
    fields_[i]->setRange(i < 3 ? -1000 : (i < 6 ? -360 : 0.001), i < 3 ? 1000 : (i < 6 ? 360 : 1000));
    fields_[i]->setDecimals(i < 3 ? 4 : (i < 6 ? 3 : 5));
    fields_[i]->setKeyboardTracking(false);
    connect(fields_[i], &QDoubleSpinBox::valueChanged, this, [this] {
      if (!updating_fields_) ApplyFields();
    });
    nl->addRow(tr(field_names[i]), fields_[i]);
  }
  controls->addWidget(numbers);

  auto* actions = new QGridLayout;
  auto* undo = new QPushButton(tr("Undo"), central);
  auto* redo = new QPushButton(tr("Redo"), central);
  auto* reset = new QPushButton(tr("Reset"), central);
  save_button_ = new QPushButton(tr("Save (Ctrl+S)"), central);
  save_button_->setObjectName("save");
  connect(undo, &QPushButton::clicked, this, [this] { Undo(); });
  connect(redo, &QPushButton::clicked, this, [this] { Redo(); });
  connect(reset, &QPushButton::clicked, this, [this] { ResetPose(); });
  connect(save_button_, &QPushButton::clicked, this, [this] { Save(); });
  actions->addWidget(undo, 0, 0);
  actions->addWidget(redo, 0, 1);
  actions->addWidget(reset, 1, 0);
  actions->addWidget(save_button_, 1, 1);
  // Refine: one button (Cancel while running), the progress, and the candidate's decision.
  auto* refine = new QGridLayout;
  refine_button_ = new QPushButton(tr("Refine"), central);
  refine_button_->setObjectName("refine");
  refine_button_->setToolTip(tr("Ctrl+R: runs the HOI-Gaussian optimizer (as hoi-optimize) from the current pose"));
  connect(refine_button_, &QPushButton::clicked, this,
          [this] { refine_running() ? CancelRefine() : (void)StartRefine(); });
  refine_progress_ = new QProgressBar(central);
  refine_progress_->setObjectName("refine_progress");
  refine_progress_->setRange(0, 1);
  refine_progress_->setValue(0);
  refine_progress_->setFormat(tr("%v / %m"));
  accept_candidate_ = new QPushButton(tr("Accept"), central);
  accept_candidate_->setObjectName("accept_candidate");
  accept_candidate_->setToolTip(tr("Ctrl+Return: the refined pose becomes the pose (one undoable step)"));
  discard_candidate_ = new QPushButton(tr("Discard"), central);
  discard_candidate_->setObjectName("discard_candidate");
  discard_candidate_->setToolTip(tr("Esc on the photo or a view: drop the refined pose"));
  connect(accept_candidate_, &QPushButton::clicked, this, [this] { AcceptCandidate(); });
  connect(discard_candidate_, &QPushButton::clicked, this, [this] { DiscardCandidate(); });
  refine->addWidget(refine_button_, 0, 0);
  refine->addWidget(refine_progress_, 0, 1);
  refine->addWidget(accept_candidate_, 1, 0);
  refine->addWidget(discard_candidate_, 1, 1);
  // "Cannot annotate": a flag with a reason, shown while set, cleared by its button.
  auto* flag_row = new QHBoxLayout;
  auto* cannot = new QPushButton(tr("Cannot annotate… (Ctrl+K)"), central);
  cannot->setObjectName("cannot_annotate");
  clear_flag_ = new QPushButton(tr("Clear flag"), central);
  clear_flag_->setObjectName("clear_cannot_annotate");
  clear_flag_->setEnabled(false);
  connect(cannot, &QPushButton::clicked, this, [this] { AskCannotAnnotate(); });
  connect(clear_flag_, &QPushButton::clicked, this, [this] { ClearCannotAnnotate(); });
  flag_row->addWidget(cannot);
  flag_row->addWidget(clear_flag_);
  controls->addLayout(flag_row);
  flag_label_ = new QLabel(central);
  flag_label_->setObjectName("flag_label");
  flag_label_->setWordWrap(true);
  flag_label_->setStyleSheet("color: #e04040; font-weight: bold;");
  flag_label_->hide();
  controls->addWidget(flag_label_);
  readout_label_ = new QLabel(central);
  readout_label_->setObjectName("readout");
  readout_label_->setStyleSheet("font-family: monospace; font-size: 9pt;");
  readout_label_->setWordWrap(true);  // a narrow window wraps it rather than cutting it
  readout_label_->setToolTip(
      tr("collision and contact are fractions of the object's size; \"…\": still the "
         "previous pose's (the update follows)"));
  readout_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  pose_label_ = new QLabel(central);
  pose_label_->setWordWrap(true);
  controls->addWidget(pose_label_);
  controls->addStretch(1);
  auto* scroll = new QScrollArea(central);
  scroll->setObjectName("side_panel");
  scroll->setWidget(panel);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setMinimumHeight(40);
  auto* right = new QVBoxLayout;
  right->addWidget(readout_label_);
  right->addLayout(actions);
  right->addLayout(refine);
  right->addWidget(scroll, 1);

  auto* layout = new QHBoxLayout(central);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addLayout(left, 3);
  layout->addLayout(right, 1);

  auto* settings = menuBar()->addMenu(tr("&Settings"));
  settings->addAction(tr("Keyboard shortcuts…"), this, [this] { shortcuts_->ShowSettingsDialog(); });
  scoring_label_ = new QLabel(this);
  statusBar()->addPermanentWidget(scoring_label_);
  autosave_label_ = new QLabel(this);
  autosave_label_->setObjectName("autosave_indicator");
  statusBar()->addPermanentWidget(autosave_label_);
  SetAutosaveText(tr("autosave: nothing to save"));
  // Enter in a pose field applies it and Escape reverts it; both give the keyboard back to the
  // photo, so the movement keys work again.
  for (QDoubleSpinBox* f : fields_) {
    f->installEventFilter(this);
    if (auto* edit = f->findChild<QLineEdit*>()) edit->installEventFilter(this);
  }
  UpdateRefineUi();
  statusBar()->showMessage(tr("F1: keyboard shortcuts"));
  main_view_->setFocusPolicy(Qt::StrongFocus);
  for (gui::ImageView* v : novel_) v->setFocusPolicy(Qt::StrongFocus);
  // 1500×950 where the screen has room, else the screen's available size (1280×720, or
  // 640×360 logical at QT_SCALE_FACTOR=2, fit: the side panel scrolls).
  QSize size(1500, 950);
  if (const QScreen* screen = QGuiApplication::primaryScreen())
    size = size.boundedTo(screen->availableGeometry().size());
  resize(size);
}

bool AlignWindow::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::KeyPress) {
    auto* field = qobject_cast<QDoubleSpinBox*>(watched);
    const int key = static_cast<QKeyEvent*>(event)->key();
    if (!field && watched->parent()) field = qobject_cast<QDoubleSpinBox*>(watched->parent());  // its line edit
    if (field && std::find(fields_.begin(), fields_.end(), field) != fields_.end() &&
        (key == Qt::Key_Return || key == Qt::Key_Enter || key == Qt::Key_Escape)) {
      if (key == Qt::Key_Escape) {
        UpdateFields();  // back to the pose's values
      } else {
        field->interpretText();  // applies the typed value (valueChanged → ApplyFields)
      }
      main_view_->setFocus();
      return true;
    }
  }
  return QMainWindow::eventFilter(watched, event);
}

void AlignWindow::BindShortcuts() {
  shortcuts_ = new gui::ShortcutManager(this, gui::App::kAlign);
  auto* s = shortcuts_;
  struct Key {
    const char* id;
    const char* text;
    Qt::Key key;
    Op op;
    int axis, sign;
  };
  const Key keys[] = {
      {"translate_minus_x", "Translate −x (left)", Qt::Key_A, Op::kTranslate, 0, -1},
      {"translate_plus_x", "Translate +x (right)", Qt::Key_D, Op::kTranslate, 0, +1},
      {"translate_minus_y", "Translate −y (up)", Qt::Key_W, Op::kTranslate, 1, -1},
      {"translate_plus_y", "Translate +y (down)", Qt::Key_S, Op::kTranslate, 1, +1},
      {"translate_minus_z", "Translate −z (toward the camera)", Qt::Key_Q, Op::kTranslate, 2, -1},
      {"translate_plus_z", "Translate +z (away from the camera)", Qt::Key_E, Op::kTranslate, 2, +1},
      {"rotate_minus_x", "Rotate −x", Qt::Key_I, Op::kRotate, 0, -1},
      {"rotate_plus_x", "Rotate +x", Qt::Key_K, Op::kRotate, 0, +1},
      {"rotate_minus_y", "Rotate −y", Qt::Key_J, Op::kRotate, 1, -1},
      {"rotate_plus_y", "Rotate +y", Qt::Key_L, Op::kRotate, 1, +1},
      {"rotate_minus_z", "Rotate −z", Qt::Key_U, Op::kRotate, 2, -1},
      {"rotate_plus_z", "Rotate +z", Qt::Key_O, Op::kRotate, 2, +1},
      {"scale_down", "Scale down", Qt::Key_Minus, Op::kScale, 0, -1},
      {"scale_up", "Scale up", Qt::Key_Equal, Op::kScale, 0, +1},
  };
  for (const Key& k : keys) {
    s->Add(k.id, tr(k.text) + tr(" (fine)"), QKeySequence(k.key), [this, k] { Step(k.op, k.axis, k.sign, false); });
    s->Add(QString(k.id) + "_coarse", tr(k.text) + tr(" (coarse)"), QKeySequence(Qt::SHIFT | k.key),
           [this, k] { Step(k.op, k.axis, k.sign, true); });
  }
  s->Add("undo", tr("Undo step"), QKeySequence(Qt::CTRL | Qt::Key_Z), [this] { Undo(); });
  s->Add("redo", tr("Redo step"), QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_Z), [this] { Redo(); });
  s->Add("reset", tr("Reset to the starting pose"), QKeySequence(Qt::CTRL | Qt::Key_Backspace),
         [this] { ResetPose(); });
  // Return saves only from the photo and the novel views: in the jump box, a pose field or a
  // combo it does what that widget does.
  const QList<QWidget*> canvas = {main_view_, novel_[0], novel_[1], novel_[2]};
  s->Add("save", tr("Save the fine pose"), QKeySequence(Qt::CTRL | Qt::Key_S), [this] { Save(); });
  s->Add(
      "save_return", tr("Save the fine pose (on the photo or a view)"), QKeySequence(Qt::Key_Return),
      [this] { Save(); }, canvas);
  s->Add(
      "save_enter", tr("Save the fine pose (keypad, on the photo or a view)"), QKeySequence(Qt::Key_Enter),
      [this] { Save(); }, canvas);
  s->Add("refine", tr("Refine: run the optimizer from the current pose"), QKeySequence(Qt::CTRL | Qt::Key_R),
         [this] { StartRefine(); });
  s->Add("refine_accept", tr("Accept the refined pose (one undoable step)"), QKeySequence(Qt::CTRL | Qt::Key_Return),
         [this] { AcceptCandidate(); });
  s->Add(
      "refine_discard", tr("Cancel the refine / discard its result (on the photo or a view)"),
      QKeySequence(Qt::Key_Escape), [this] { refine_running() ? CancelRefine() : DiscardCandidate(); }, canvas);
  s->Add("cannot_annotate", tr("Cannot annotate… (a reason)"), QKeySequence(Qt::CTRL | Qt::Key_K),
         [this] { AskCannotAnnotate(); });
  s->Add("toggle_axes", tr("Camera / object axes"), QKeySequence(Qt::Key_X),
         [this] { axes_->setCurrentIndex(1 - axes_->currentIndex()); });
  s->Add("toggle_wire", tr("Show/hide wireframes"), QKeySequence(Qt::Key_G), [this] { show_wire_->toggle(); });
  s->Add("toggle_silhouette", tr("Show/hide silhouettes"), QKeySequence(Qt::Key_T),
         [this] { show_silhouette_->toggle(); });
  s->Add("next", tr("Next sample"), QKeySequence(Qt::Key_PageDown), [this] { queue_->Navigate(+1); });
  s->Add("previous", tr("Previous sample"), QKeySequence(Qt::Key_PageUp), [this] { queue_->Navigate(-1); });
  s->Add("next_unannotated", tr("Next unannotated sample"), QKeySequence(Qt::Key_N),
         [this] { queue_->Navigate(+1, true); });
  s->Add("settings", tr("Keyboard shortcut settings"), QKeySequence(Qt::CTRL | Qt::Key_Comma),
         [this] { shortcuts_->ShowSettingsDialog(); });
  gui::BindQueueDockKey(s, this);
  review_->BindShortcuts(s);
}

double AlignWindow::step(Op op, bool coarse) const {
  const int i = static_cast<int>(op);
  const double v = (coarse ? coarse_steps_[i] : fine_steps_[i])->value();
  switch (op) {
    case Op::kTranslate:
      return v / 100.0;  // cm → m
    case Op::kRotate:
      return v * M_PI / 180.0;  // ° → rad
    case Op::kScale:
      return v / 100.0;  // % → fraction
  }
  return v;
}

std::vector<gui::SampleState> AlignWindow::StatesOf(const std::vector<store::Sample>& samples) const {
  // The whole list: two bulk queries; one sample (after a save): its own records.
  std::map<std::string, store::ObjectPose> fine;
  std::map<std::string, store::CannotAnnotateFlag> flags;
  if (samples.size() == 1) {
    if (auto p = store_->LatestPose(samples[0].name, store::kStageFine)) fine.emplace(samples[0].name, *p);
    if (auto f = store_->CannotAnnotate(samples[0].name)) flags.emplace(samples[0].name, *f);
  } else {
    fine = store_->LatestPosesOfStage(store::kStageFine);
    flags = store_->CurrentCannotAnnotateFlags();
  }
  std::vector<gui::SampleState> out;
  out.reserve(samples.size());
  for (const store::Sample& s : samples) {
    gui::SampleState& st = out.emplace_back();
    if (const auto f = fine.find(s.name); f != fine.end()) {
      st.done = true;
      st.annotator = Q(f->second.author.annotator);
      st.status = tr("fine by %1").arg(st.annotator);
    }
    // A "cannot annotate" flag counts as done (next unannotated skips it).
    if (const auto f = flags.find(s.name); f != flags.end()) {
      st.done = true;
      st.annotator = Q(f->second.annotator);
      st.status = tr("cannot annotate: %1").arg(Q(f->second.reason));
    }
  }
  return out;
}

void AlignWindow::OrderQueue(std::vector<store::Sample>& samples) {
  // Lowest human+object IoU of the starting pose first; samples not scored yet keep their
  // (name) order after the scored ones.
  std::stable_sort(samples.begin(), samples.end(), [this](const store::Sample& a, const store::Sample& b) {
    const auto ia = iou_cache_.find(a.name), ib = iou_cache_.find(b.name);
    if (ib == iou_cache_.end()) return ia != iou_cache_.end();
    if (ia == iou_cache_.end()) return false;
    return ia->second < ib->second;
  });
}

bool AlignWindow::prefetch_pending() const { return prefetcher_->pending(); }
bool AlignWindow::scoring_pending() const { return scorer_->running(); }
int AlignWindow::scorer_computed() const { return scorer_->computed(); }

std::optional<double> AlignWindow::queue_score(const QString& sample) const {
  const auto it = iou_cache_.find(sample.toStdString());
  if (it == iou_cache_.end()) return std::nullopt;
  return it->second;
}

void AlignWindow::StartScoring() {
  std::vector<std::string> names;
  for (const QString& n : queue_->listed()) names.push_back(n.toStdString());
  scorer_->Start(std::move(names));
}

void AlignWindow::OnScored(const QHash<QString, double>& figures) {
  for (auto it = figures.begin(); it != figures.end(); ++it) iou_cache_[it.key().toStdString()] = it.value();
  queue_->Reorder();
}

void AlignWindow::OnScoringProgress(int checked, int total) {
  scoring_label_->setText(checked < total ? tr("ordering the queue: %1 / %2 samples scored").arg(checked).arg(total)
                                          : tr("queue ordered (%1 samples)").arg(total));
}

bool AlignWindow::OpenFirst() {
  // The photo starts with the keyboard focus (Return saves from there). Opening a sample later
  // never moves the focus: a second Return typed into the jump box while the sample loads
  // must not land on the canvas and save.
  main_view_->setFocus();
  QString hint;
  if (options_.review) {
    hint = tr("no sample has a fine pose or a \"cannot annotate\" flag to review yet");
  } else if (!options_.all_samples) {
    hint =
        tr("no sample has passed filtering (human and object both \"pass\"): decide samples in hoi-filter "
           "first, or start hoi-align with --all to align every sample");
  } else {
    hint = tr("the store has no samples (or none assigned to %1): import some with hoi-store import")
               .arg(Q(options_.annotator));
  }
  return gui::OpenFirstSample(*queue_, hint);
}

fs::path AlignWindow::DraftPath(const QString& sample) const {
  QString flat = sample;
  flat.replace('/', "__");
  const fs::path dir = store::LocalDir(options_.store, "drafts");
  return dir / (flat.toStdString() + "." + options_.annotator + ".align_pose.json");
}

std::any AlignWindow::Prepare(const gui::SampleScene& sc, const AlignOptions& options,
                              const gui::DecimationCache& cache) {
  auto p = std::make_shared<Prepared>();
  p->human_silhouette = HumanSilhouette(sc);
  p->human_wire = cv::Mat::zeros(sc.photo.size(), CV_8UC3);
  if (sc.human.NumVertices()) camera::DrawWireframe(p->human_wire, sc.camera, sc.human, cv::Vec3b(255, 170, 60));
  cv::cvtColor(p->human_wire, p->human_wire_mask, cv::COLOR_RGB2GRAY);
  p->human_wire_mask = p->human_wire_mask > 0;
  cv::Mat tinted(sc.photo.size(), CV_8UC3, cv::Scalar(40, 220, 255));
  cv::addWeighted(tinted, kTintAlpha, sc.photo, 1 - kTintAlpha, 0, p->object_tint);
  // Drawing aids: decimated copies of big meshes for the object wireframe and novel views
  // (computed once per mesh content, gui::DecimationCache).
  p->object_wire_canonical = cache.Decimated(sc.object_canonical, options.wireframe_max_vertices);
  p->human_view = cache.Decimated(sc.human, options.novel_view_max_vertices);
  p->object_view = cache.Decimated(sc.object_canonical, options.novel_view_max_vertices);
  p->canonical_size = metrics::ObjectSize(sc.object_canonical, sc.sample.name + " object mesh");
  p->canonical_centroid = sc.object_canonical.VertexCentroid();
  const mesh::SurfaceSamples object_samples =
      mesh::SampleSurface(sc.object_canonical, options.collision_samples, 20250602);
  metrics::CollisionOptions co;
  co.human_samples = options.collision_samples;
  if (sc.human.NumVertices()) {
    p->collision = std::make_shared<metrics::CollisionEvaluator>(sc.human, sc.object_canonical, object_samples, co);
  }
  p->object_query = std::make_shared<geometry::MeshQuery>(sc.object_canonical.vertices, sc.object_canonical.faces);
  return p;
}

void AlignWindow::LoadSample(const QString& name) {
  // The previous sample's pose in progress goes to its draft first; its deferred views and
  // metrics and a refine of it are moot now.
  StopRefine();
  candidate_.reset();
  deferred_timer_.stop();
  if (draft_dirty_) WriteDraft();
  ++loads_started_;
  std::shared_ptr<Prepared> prepared;
  try {
    std::shared_ptr<gui::PreparedScene> p = prefetcher_->Take(*store_, name.toStdString());
    if (!p) {
      p = std::make_shared<gui::PreparedScene>();
      p->scene = gui::LoadSampleScene(*store_, name.toStdString(), StagePreference());
      p->extras = Prepare(p->scene, options_, decimation_cache_);
    }
    scene_ = std::move(p->scene);
    prepared = std::any_cast<std::shared_ptr<Prepared>>(p->extras);
  } catch (const std::exception& e) {
    scene_.reset();
    shown_.clear();
    Status(tr("cannot load %1: %2").arg(name, e.what()));
    PrefetchNeighbours(name);
    return;
  }
  const gui::SampleScene& sc = *scene_;
  seen_pose_id_ = gui::SeenId(*store_, sc.sample.name, store::ResultKind::kPose);
  start_pose_ = sc.ObjectPose();
  pose_ = start_pose_;
  undo_.clear();
  redo_.clear();
  drag_start_.reset();
  QString note =
      sc.pose_stage.empty() ? tr("no pose yet: identity") : tr("starting from stage %1").arg(Q(sc.pose_stage));
  // Crash recovery: the autosaved pose in progress.
  const fs::path draft = DraftPath(name);
  if (fs::exists(draft)) {
    try {
      pose_ = store::Sim3FromJson(ReadJsonFile(draft).at("object_from_canonical"), draft.string());
      undo_.push_back(Edit{false, start_pose_, {}});
      note += tr(" · restored the autosaved pose");
    } catch (const std::exception& e) {
      note += tr(" · autosave unreadable: %1").arg(e.what());
    }
  }
  // Caches: human silhouette, its tint and wireframe layers, metrics helpers (prepared in the
  // background for the neighbours of the open sample, else here).
  human_silhouette_ = prepared->human_silhouette;
  human_wire_ = prepared->human_wire;
  human_wire_mask_ = prepared->human_wire_mask;
  object_tint_ = prepared->object_tint;
  overlay_base_key_ = -1;
  object_wire_canonical_ = prepared->object_wire_canonical;
  canonical_size_ = prepared->canonical_size;
  canonical_centroid_ = prepared->canonical_centroid;
  collision_ = prepared->collision;
  object_query_ = prepared->object_query;
  contact_parts_.clear();
  if (auto c = store_->LatestAnnotatedContactParts(name.toStdString())) contact_parts_ = c->part_ids;
  // Novel views of human + object about their common centre; the actors are built once per
  // sample and the object then moves by its user transform only.
  renderer_->Clear();
  renderer_->AddMesh(prepared->human_view, {225, 170, 120});
  renderer_->AddMesh(prepared->object_view, {90, 200, 230});
  candidate_slot_ = renderer_->AddMesh(prepared->object_view, {255, 60, 220});
  renderer_->SetUniformColor(candidate_slot_, {255, 60, 220});  // over a textured object's colours
  renderer_->SetWireframe(candidate_slot_, true);
  renderer_->SetVisible(candidate_slot_, false);
  const mesh::TriangleMesh obj_start = sc.ObjectInWorld(pose_);
  const camera::Bounds b = camera::MeshBounds({&sc.human, &obj_start});
  for (int i = 0; i < 3; ++i) {
    novel_cameras_[i] = camera::NovelViewCamera(static_cast<camera::NovelView>(i), b, options_.novel_view_size,
                                                options_.novel_view_size);
  }
  pose_label_->setText(note);
  UpdateFlagUi();
  UpdateRefineUi();
  {
    Readout start;
    cv::Mat silhouette;
    ComputeIoU(start_pose_, start, silhouette);
    start_object_iou_ = start.object_iou;
  }
  Update();
  FlushUpdates();        // a freshly opened sample shows everything at once
  draft_dirty_ = false;  // nothing changed yet (a restored draft is already on disk)
  autosave_timer_.stop();
  SetAutosaveText(fs::exists(draft) ? tr("autosave: draft restored") : tr("autosave: nothing to save"));
  shown_ = name;
  Status(tr("opened %1 (%2)").arg(name, note));
  PrefetchNeighbours(name);
}

void AlignWindow::PrefetchNeighbours(const QString& name) { prefetcher_->Want(queue_->Neighbours(name)); }

void AlignWindow::ComputeIoU(const geometry::Sim3& pose, Readout& out, cv::Mat& silhouette) const {
  QElapsedTimer timer;
  timer.start();
  const gui::SampleScene& sc = *scene_;
  silhouette = ObjectSilhouette(sc.camera, sc.ObjectInWorld(pose));
  const metrics::ProjectionIoU iou =
      metrics::ProjectionIoUFromSilhouettes(human_silhouette_, silhouette, sc.person_mask, sc.object_mask);
  out.object_iou = iou.object;
  out.human_object_iou = iou.human_object;
  out.iou_ms = timer.nsecsElapsed() / 1e6;
  out.ms = out.iou_ms + out.metrics_ms;
}

void AlignWindow::ComputeMetrics(const geometry::Sim3& pose, Readout& out) const {
  QElapsedTimer timer;
  timer.start();
  const gui::SampleScene& sc = *scene_;
  const double size = canonical_size_ * pose.scale;
  const geometry::Sim3 cam_from_object = sc.world_from_body * pose;
  out.collision = collision_ ? collision_->Evaluate(cam_from_object, size).value : 0.0;
  out.contact = -1;
  const body::PartMap* part_map = part_maps_.For(static_cast<int>(sc.human.NumVertices()));
  if (part_map && !contact_parts_.empty()) {
    // Human vertices in the canonical object frame; distances there scale by the pose scale.
    const geometry::Points in_canonical = cam_from_object.Inverse().Apply(sc.human.vertices);
    out.contact =
        metrics::ContactDistance(in_canonical, *part_map, contact_parts_, *object_query_, pose.scale, size).value;
  }
  out.metrics_pending = false;
  out.metrics_ms = timer.nsecsElapsed() / 1e6;
  out.ms = out.iou_ms + out.metrics_ms;
}

void AlignWindow::RebuildOverlayBase(int key) {
  const gui::SampleScene& sc = *scene_;
  overlay_base_ = sc.photo.clone();
  if (show_silhouette_->isChecked() && show_human_->isChecked()) {
    cv::Mat tinted = sc.photo.clone();
    tinted.setTo(cv::Scalar(255, 150, 40), human_silhouette_);
    cv::addWeighted(tinted, kTintAlpha, sc.photo, 1 - kTintAlpha, 0, overlay_base_);
  }
  if (show_wire_->isChecked() && show_human_->isChecked()) human_wire_.copyTo(overlay_base_, human_wire_mask_);
  overlay_base_key_ = key;
}

void AlignWindow::DrawOverlay() {
  // Layers, bottom to top: photo, human tint, object tint (over the human's), human
  // wireframe, object wireframe, the refined candidate's wireframe. Only the object's layers
  // change with the pose.
  const int key =
      (show_silhouette_->isChecked() ? 1 : 0) | (show_wire_->isChecked() ? 2 : 0) | (show_human_->isChecked() ? 4 : 0);
  if (key != overlay_base_key_ || overlay_base_.empty()) RebuildOverlayBase(key);
  cv::Mat img = overlay_base_.clone();
  if (show_object_->isChecked() && show_silhouette_->isChecked()) {
    const cv::Rect roi = cv::boundingRect(object_silhouette_);
    if (roi.area() > 0) {
      cv::Mat mask = object_silhouette_(roi).clone();
      if (show_wire_->isChecked() && show_human_->isChecked()) mask.setTo(0, human_wire_mask_(roi));
      object_tint_(roi).copyTo(img(roi), mask);
    }
  }
  if (show_object_->isChecked() && show_wire_->isChecked()) DrawObjectWire(img, pose_, cv::Vec3b(40, 230, 255));
  // The refined candidate, whatever the toggles say (it is what the annotator decides on).
  if (candidate_) DrawObjectWire(img, *candidate_, cv::Vec3b(255, 60, 220));
  main_view_->SetImage(img);
}

void AlignWindow::DrawObjectWire(cv::Mat& img, const geometry::Sim3& pose, const cv::Vec3b& rgb) const {
  // Drawn into the wireframe mesh's projected bounding box only (DrawWireframe rasterizes its
  // own depth buffer over the image it is given).
  const gui::SampleScene& sc = *scene_;
  const mesh::TriangleMesh wire = object_wire_canonical_.Transformed(sc.world_from_body * pose);
  const std::optional<cv::Rect> roi = ProjectedBounds(sc.camera, wire.vertices, 1);
  if (!roi) {
    camera::DrawWireframe(img, sc.camera, wire, rgb);
  } else if (roi->area() > 0) {
    cv::Mat sub = img(*roi);
    camera::DrawWireframe(sub, Cropped(sc.camera, *roi), wire, rgb);
  }
}

void AlignWindow::RenderNovelViews() {
  const gui::SampleScene& sc = *scene_;
  renderer_->SetTransform(1, sc.world_from_body * pose_);
  renderer_->SetVisible(0, show_human_->isChecked());
  renderer_->SetVisible(1, show_object_->isChecked());
  if (candidate_slot_ >= 0) {
    renderer_->SetVisible(candidate_slot_, candidate_.has_value());
    if (candidate_) renderer_->SetTransform(candidate_slot_, sc.world_from_body * *candidate_);
  }
  for (int i = 0; i < 3; ++i) novel_[i]->SetImage(renderer_->Render(novel_cameras_[i]));
}

void AlignWindow::Update() {
  if (!scene_) return;
  QElapsedTimer timer;
  timer.start();
  ComputeIoU(pose_, readout_, object_silhouette_);
  readout_.metrics_pending = true;
  QElapsedTimer ot;
  ot.start();
  DrawOverlay();
  pending_overlay_ms_ = ot.nsecsElapsed() / 1e6;
  UpdateFields();
  UpdateReadoutLabel();
  ++changes_since_deferred_;
  deferred_timer_.start();  // one pending deferred update, whatever the number of changes
  ScheduleAutosave();
  pending_immediate_ms_ = timer.nsecsElapsed() / 1e6;
}

void AlignWindow::DeferredUpdate() {
  deferred_timer_.stop();
  if (!scene_) return;
  QElapsedTimer timer;
  timer.start();
  ComputeMetrics(pose_, readout_);
  QElapsedTimer vt;
  vt.start();
  RenderNovelViews();
  timings_.views_ms = vt.nsecsElapsed() / 1e6;
  UpdateReadoutLabel();
  timings_.deferred_ms = timer.nsecsElapsed() / 1e6;
  timings_.immediate_ms = pending_immediate_ms_;
  timings_.overlay_ms = pending_overlay_ms_;
  timings_.coalesced = changes_since_deferred_;
  changes_since_deferred_ = 0;
}

void AlignWindow::FlushUpdates() {
  if (deferred_timer_.isActive()) DeferredUpdate();
  if (draft_dirty_) WriteDraft();
}

void AlignWindow::UpdateReadoutLabel() { readout_label_->setText(readout_text()); }

QString AlignWindow::readout_text() const {
  // One row per figure; with a refined candidate its figure follows an arrow. Collision and
  // contact are fractions of the object's size (metrics::CollisionEvaluator, ContactDistance);
  // " …": still the previous pose's (the deferred update follows).
  const QString pending = readout_.metrics_pending ? QStringLiteral(" …") : QString();
  const bool c = candidate_.has_value();
  const Readout& k = candidate_readout_;
  const auto num = [](double v) { return v < 0 ? QStringLiteral("—") : QString::number(v, 'f', 4); };
  const auto row = [&](const QString& name, double now, double refined, const QString& unit, bool may_pend) {
    QString line = QStringLiteral("%1 %2").arg(name, -12).arg(num(now));
    if (may_pend) line += pending;
    if (c) line += QStringLiteral(" → %1").arg(num(refined));
    if (!unit.isEmpty()) line += QStringLiteral(" %1").arg(unit);
    return line + '\n';
  };
  QString t;
  if (c) t += tr("now → refined\n");
  t += row(tr("object IoU"), readout_.object_iou, k.object_iou, {}, false);
  t += row(tr("h+o IoU"), readout_.human_object_iou, k.human_object_iou, {}, false);
  t += row(tr("collision"), readout_.collision, k.collision, tr("× obj size"), true);
  const bool no_parts = readout_.contact < 0 && (!c || k.contact < 0);
  t += row(tr("contact"), readout_.contact, k.contact, no_parts ? tr("(no parts)") : tr("× obj size"), !no_parts);
  t += tr("%1 + %2 ms, views %3 ms")
           .arg(readout_.iou_ms, 0, 'f', 1)
           .arg(readout_.metrics_ms, 0, 'f', 1)
           .arg(timings_.views_ms, 0, 'f', 1);
  return t;
}

void AlignWindow::UpdateFields() {
  updating_fields_ = true;
  const Eigen::Vector3d aa = geometry::AxisAngleFromRotation(pose_.rotation) * 180.0 / M_PI;
  for (int i = 0; i < 3; ++i) fields_[i]->setValue(pose_.translation(i));
  for (int i = 0; i < 3; ++i) fields_[3 + i]->setValue(aa(i));
  fields_[6]->setValue(pose_.scale);
  updating_fields_ = false;
}

void AlignWindow::ApplyFields() {
  if (!scene_) return;
  geometry::Sim3 p;
  for (int i = 0; i < 3; ++i) p.translation(i) = fields_[i]->value();
  p.rotation = geometry::RotationFromAxisAngle(
      Eigen::Vector3d(fields_[3]->value(), fields_[4]->value(), fields_[5]->value()) * M_PI / 180.0);
  p.scale = fields_[6]->value();
  SetPose(p);
}

void AlignWindow::ScheduleAutosave() {
  if (!draft_dirty_) SetAutosaveText(tr("autosave: pending…"));
  draft_dirty_ = true;
  if (autosave_timer_.isActive()) return;
  const qint64 since = since_draft_.isValid() ? since_draft_.elapsed() : kAutosaveIntervalMs;
  autosave_timer_.start(static_cast<int>(std::max<qint64>(0, kAutosaveIntervalMs - since)));
}

void AlignWindow::WriteDraft() {
  autosave_timer_.stop();
  draft_dirty_ = false;
  if (!scene_) return;
  QElapsedTimer timer;
  timer.start();
  const fs::path draft = DraftPath(Q(scene_->sample.name));
  try {
    if (pose_.translation == start_pose_.translation && pose_.rotation == start_pose_.rotation &&
        pose_.scale == start_pose_.scale) {
      std::error_code ec;
      fs::remove(draft, ec);
      SetAutosaveText(tr("autosave: no change to keep"));
    } else {
      fs::create_directories(draft.parent_path());
      WriteJsonFile(draft, {{"sample", scene_->sample.name},
                            {"annotator", options_.annotator},
                            {"object_from_canonical", store::Sim3ToJson(pose_)}});
      SetAutosaveText(tr("autosaved %1 (draft, not saved)").arg(QTime::currentTime().toString("HH:mm:ss")));
    }
  } catch (const std::exception& e) {
    Status(tr("autosave failed: %1").arg(e.what()));
    SetAutosaveText(tr("⚠ autosave failed"));
  }
  since_draft_.start();
  timings_.autosave_ms = timer.nsecsElapsed() / 1e6;
}

void AlignWindow::SetPose(const geometry::Sim3& p) {
  if (!scene_) return;
  if (!p.IsValid()) {
    Status(tr("invalid pose ignored"));
    UpdateFields();
    return;
  }
  undo_.push_back(Edit{false, pose_, {}});
  redo_.clear();
  pose_ = p;
  Update();
}

namespace {
// delta acts about the point c (body frame): back · delta · to_origin.
geometry::Sim3 AboutPoint(const geometry::Sim3& delta, const Eigen::Vector3d& c) {
  geometry::Sim3 to_origin, back;
  to_origin.translation = -c;
  back.translation = c;
  return back * delta * to_origin;
}
}  // namespace

void AlignWindow::ApplyDelta(const geometry::Sim3& delta) {
  // delta acts about the object's current vertex centroid (body frame).
  SetPose(AboutPoint(delta, pose_ * canonical_centroid_) * pose_);
}

void AlignWindow::ApplyDeltaNoUndo(const geometry::Sim3& delta) {
  const geometry::Sim3 p = AboutPoint(delta, pose_ * canonical_centroid_) * pose_;
  if (!p.IsValid()) return;
  pose_ = p;
  Update();
}

void AlignWindow::Step(Op op, int axis, int sign, bool coarse) {
  if (!scene_) return;
  const double amount = sign * step(op, coarse);
  const bool object_axes = axes_->currentIndex() == 1;
  const Eigen::Vector3d dir = object_axes ? Eigen::Vector3d(pose_.rotation * Axis(axis)) : Axis(axis);
  geometry::Sim3 d;
  switch (op) {
    case Op::kTranslate:
      d.translation = amount * dir;
      break;
    case Op::kRotate:
      d.rotation = geometry::RotationFromAxisAngle(amount * dir);
      break;
    case Op::kScale:
      d.scale = 1.0 + amount;
      break;
  }
  ApplyDelta(d);
}

void AlignWindow::Translate(const Eigen::Vector3d& delta) {
  geometry::Sim3 d;
  d.translation = delta;
  ApplyDelta(d);
}

void AlignWindow::BeginDrag(int) {
  if (scene_) drag_start_ = pose_;
}

void AlignWindow::DragInView(int view, const QPointF& from, const QPointF& to) {
  if (!scene_ || !drag_start_) return;
  const QPointF a = novel_[view]->WidgetToImage(from), b = novel_[view]->WidgetToImage(to);
  const camera::PinholeCamera& cam = novel_cameras_[view];
  // World = camera frame of the photo; the body frame differs by a translation only, so a
  // world-frame direction is the same body-frame direction.
  const Eigen::Vector3d c_world = scene_->world_from_body * (pose_ * canonical_centroid_);
  const double depth = (cam.cam_from_world_rotation * c_world + cam.cam_from_world_translation).z();
  if (!(depth > 0)) return;
  // Pixel motion at the object's depth → metres along the view's image axes (x right, y down).
  const Eigen::Vector3d in_cam((b.x() - a.x()) * depth / cam.fx, (b.y() - a.y()) * depth / cam.fy, 0);
  geometry::Sim3 d;
  d.translation = cam.cam_from_world_rotation.transpose() * in_cam;
  ApplyDeltaNoUndo(d);
}

void AlignWindow::EndDrag(int) {
  if (!drag_start_) return;
  const geometry::Sim3 before = *drag_start_;
  drag_start_.reset();
  if (before.translation == pose_.translation && before.rotation == pose_.rotation && before.scale == pose_.scale) {
    return;
  }
  undo_.push_back(Edit{false, before, {}});  // the whole drag is one step
  redo_.clear();
  Status(tr("moved in the view plane"));
}

void AlignWindow::ApplyEdit(const Edit& e, std::vector<Edit>& inverse_to) {
  if (e.is_flag) {
    const auto current = cannot_annotate();
    const Edit inverse{true, {}, current ? std::optional<std::string>(current->reason) : std::nullopt};
    if (!WriteFlag(e.flag)) return;
    inverse_to.push_back(inverse);
  } else {
    inverse_to.push_back(Edit{false, pose_, {}});
    pose_ = e.pose;
    Update();
  }
}

void AlignWindow::Undo() {
  if (undo_.empty()) return;
  const Edit e = undo_.back();
  undo_.pop_back();
  ApplyEdit(e, redo_);
  Status(e.is_flag ? tr("undo (cannot annotate flag)") : tr("undo"));
}

void AlignWindow::Redo() {
  if (redo_.empty()) return;
  const Edit e = redo_.back();
  redo_.pop_back();
  ApplyEdit(e, undo_);
  Status(e.is_flag ? tr("redo (cannot annotate flag)") : tr("redo"));
}

void AlignWindow::ResetPose() {
  SetPose(start_pose_);
  Status(tr("reset to the starting pose (%1)").arg(Q(scene_ ? scene_->pose_stage : std::string())));
}

void AlignWindow::Save() {
  if (!scene_) return;
  if (options_.review) {
    Status(tr("review mode: poses are not saved; approve (Y) or reject (Ctrl+1…4, Ctrl+E)"));
    return;
  }
  FlushUpdates();  // the readout in the message is the saved pose's
  const std::string n = scene_->sample.name;
  if (readout_.object_iou < start_object_iou_) {
    QMessageBox box(QMessageBox::Question, tr("Save a pose with a lower object IoU?"),
                    tr("The object IoU of this pose is %1, lower than the %2 of the pose %3 opened with (%4).\n\n"
                       "Save it anyway?")
                        .arg(readout_.object_iou, 0, 'f', 4)
                        .arg(start_object_iou_, 0, 'f', 4)
                        .arg(Q(n), Q(scene_->pose_stage.empty() ? std::string("no pose") : scene_->pose_stage)),
                    QMessageBox::Yes | QMessageBox::No, this);
    box.setObjectName(QStringLiteral("confirm_lower_iou"));
    box.setDefaultButton(QMessageBox::No);
    if (box.exec() != QMessageBox::Yes) {
      Status(tr("not saved: object IoU %1 is below the starting %2")
                 .arg(readout_.object_iou, 0, 'f', 4)
                 .arg(start_object_iou_, 0, 'f', 4));
      return;
    }
  }
  try {
    if (!queue_->RenewLease()) {
      Status(tr("not saved: the lease on %1 is lost").arg(Q(n)));
      return;
    }
    const auto id =
        gui::WriteWithConfirmation(this, *store_, n, store::ResultKind::kPose, options_.annotator, seen_pose_id_, [&] {
          return store_->AddPose(n, store::kStageFine, pose_, store::Author::Annotator(options_.annotator),
                                 scene_->mesh_version);
        });
    if (!id) {
      Status(tr("not saved: the other annotator's pose of %1 stays").arg(Q(n)));
      queue_->RefreshCurrent();
      return;
    }
    seen_pose_id_ = *id;
    review_->Refresh();  // a rejected result saved anew awaits review again
    start_pose_ = pose_;
    start_object_iou_ = readout_.object_iou;
    scene_->pose = store_->LatestPose(n, store::kStageFine, scene_->mesh_version);
    scene_->pose_stage = store::kStageFine;
    std::error_code ec;
    fs::remove(DraftPath(Q(n)), ec);
    autosave_timer_.stop();
    draft_dirty_ = false;
    SetAutosaveText(tr("saved to the store %1").arg(QTime::currentTime().toString("HH:mm:ss")));
    // The queue's figure of this sample is now the saved pose's, the readout's own number (kept
    // for the new basis, so the scorer does not compute it again).
    iou_cache_[n] = readout_.human_object_iou;
    try {
      store_->PutQueueScores(
          kTask,
          {{n, store::QueueScore{gui::SceneBasis(*store_, n, StagePreference()), readout_.human_object_iou, {}}}});
    } catch (const std::exception& e) {
      spdlog::warn("hoi-align: the queue figure of {} was not kept: {}", n, e.what());
    }
    Status(tr("saved %1 fine pose (%2, %3): object IoU %4")
               .arg(Q(n), Q(options_.annotator), Q(scene_->pose ? scene_->pose->created_at : std::string()))
               .arg(readout_.object_iou, 0, 'f', 4));
    queue_->RefreshCurrent();
  } catch (const std::exception& e) {
    // The store failed (e.g. its server is unreachable): the pose in progress stays in the
    // window and goes to the autosave draft now; saving again once the store answers works.
    WriteDraft();
    Status(tr("not saved (the pose in progress is kept in the autosave; save again once the store answers): %1")
               .arg(e.what()));
  }
}

std::optional<store::CannotAnnotateFlag> AlignWindow::cannot_annotate() const {
  if (!scene_) return std::nullopt;
  return store_->CannotAnnotate(scene_->sample.name);
}

bool AlignWindow::WriteFlag(const std::optional<std::string>& reason) {
  const std::string& n = scene_->sample.name;
  try {
    if (reason) {
      store_->SetCannotAnnotate(n, *reason, options_.annotator);
    } else {
      store_->ClearCannotAnnotate(n, options_.annotator);
    }
  } catch (const std::exception& e) {
    Status(tr("flag not saved: %1").arg(e.what()));
    return false;
  }
  UpdateFlagUi();
  queue_->RefreshCurrent();
  return true;
}

bool AlignWindow::MarkCannotAnnotate(const QString& reason) {
  if (!scene_) return false;
  const QString r = reason.trimmed();
  if (r.isEmpty()) {
    Status(tr("not flagged: \"cannot annotate\" needs a reason"));
    return false;
  }
  const auto before = cannot_annotate();
  if (!WriteFlag(r.toStdString())) return false;
  undo_.push_back(Edit{true, {}, before ? std::optional<std::string>(before->reason) : std::nullopt});
  redo_.clear();
  Status(tr("marked %1 as cannot annotate: %2 (%3)").arg(Q(scene_->sample.name), r, Q(options_.annotator)));
  return true;
}

bool AlignWindow::ClearCannotAnnotate() {
  if (!scene_) return false;
  const auto before = cannot_annotate();
  if (!before) {
    Status(tr("%1 has no \"cannot annotate\" flag").arg(Q(scene_->sample.name)));
    return false;
  }
  if (!WriteFlag(std::nullopt)) return false;
  undo_.push_back(Edit{true, {}, before->reason});
  redo_.clear();
  Status(tr("cleared the \"cannot annotate\" flag of %1").arg(Q(scene_->sample.name)));
  return true;
}

void AlignWindow::UpdateFlagUi() {
  const auto flag = cannot_annotate();
  clear_flag_->setEnabled(flag.has_value());
  if (flag) {
    flag_label_->setText(
        tr("⚠ cannot annotate: %1 (%2, %3)").arg(Q(flag->reason), Q(flag->annotator), Q(flag->created_at)));
    flag_label_->show();
  } else {
    flag_label_->clear();
    flag_label_->hide();
  }
}

nlohmann::json RefineConfig(const std::vector<std::string>& settings) {
  nlohmann::json config = splat::DefaultOptimizerConfig();
  splat::MergeConfig(config, splat::OptimizerPreset("full"), "preset full");
  config["hoi_loss"]["contact"]["source"] = "auto";
  // The interactive budget: fewer iterations and object Gaussians than a batch run.
  config["iterations"]["stage1"] = 60;
  config["iterations"]["stage2"] = 40;
  config["init"]["object_gaussians"] = 2000;
  config["threads"] = std::max(1, ResolveThreadCount(0) - 1);
  for (const std::string& s : settings) splat::ApplyConfigSetting(config, s);
  return config;
}

bool AlignWindow::StartRefine() {
  if (!scene_) return false;
  if (options_.review) {
    Status(tr("review mode: nothing is refined; approve (Y) or reject (Ctrl+1…4, Ctrl+E)"));
    return false;
  }
  if (refine_running()) {
    Status(tr("a refine is running (%1 / %2); Esc or Cancel stops it")
               .arg(refine_timings_.iterations)
               .arg(refine_timings_.total));
    return false;
  }
  nlohmann::json config;
  try {
    config = RefineConfig(options_.refine_settings);
  } catch (const std::exception& e) {
    Status(tr("cannot refine: %1").arg(e.what()));
    return false;
  }
  // The optimizer's input, as hoi-optimize builds it: the photo, the current masks, the human
  // and the object at the current pose in the camera's world frame; the annotated contact parts
  // when the part map matches the human mesh.
  const gui::SampleScene& sc = *scene_;
  struct Job {
    splat::OptimizerInput in;
    std::optional<body::PartMap> part_map;
  };
  auto job = std::make_shared<Job>();
  job->in.image = sc.photo;
  job->in.human_mask = sc.person_mask;
  job->in.object_mask = sc.object_mask;
  job->in.camera = sc.camera;
  job->in.human = sc.human;
  job->in.object = sc.ObjectInWorld(pose_);
  if (const body::PartMap* part_map = part_maps_.For(static_cast<int>(sc.human.NumVertices()))) {
    job->part_map = *part_map;
    job->in.part_map = &*job->part_map;
    job->in.annotated_contact_parts = contact_parts_;
  }
  DiscardCandidate();
  refine_cancel_ = CancelToken();
  const int generation = ++refine_generation_;
  refine_from_ = pose_;
  refine_timings_ = RefineTimings{};
  refine_timings_.total = config["iterations"]["stage1"].get<int>() + config["iterations"]["stage2"].get<int>();
  refine_clock_.start();
  refine_thread_ = std::thread([this, job, config, cancel = refine_cancel_, generation] {
    auto result = std::make_shared<splat::OptimizerResult>();
    QString error;
    try {
      *result = splat::OptimizeHoi(
          job->in, config,
          [this, generation](std::size_t done, std::size_t total, const std::string&) {
            QMetaObject::invokeMethod(
                this, [this, generation, done, total] { OnRefineProgress(generation, int(done), int(total)); },
                Qt::QueuedConnection);
          },
          cancel);
    } catch (const std::exception& e) {
      error = QString::fromUtf8(e.what());
    }
    QMetaObject::invokeMethod(
        this, [this, generation, result, error] { OnRefineFinished(generation, result, error); }, Qt::QueuedConnection);
  });
  UpdateRefineUi();
  Status(tr("refining %1 from the current pose (%2 iterations; contact region: %3)…")
             .arg(Q(sc.sample.name))
             .arg(refine_timings_.total)
             .arg(job->in.annotated_contact_parts.empty() ? tr("predicted") : tr("the annotated parts")));
  return true;
}

void AlignWindow::OnRefineProgress(int generation, int done, int total) {
  if (generation != refine_generation_ || !refine_running()) return;
  if (refine_timings_.first_progress_ms < 0) refine_timings_.first_progress_ms = refine_clock_.nsecsElapsed() / 1e6;
  ++refine_timings_.progress_events;
  refine_timings_.iterations = std::max(refine_timings_.iterations, done);
  refine_timings_.total = total;
  refine_progress_->setRange(0, total);
  refine_progress_->setValue(refine_timings_.iterations);
}

void AlignWindow::OnRefineFinished(int generation, const std::shared_ptr<splat::OptimizerResult>& result,
                                   const QString& error) {
  if (generation != refine_generation_ || !refine_running()) return;  // stopped: already joined
  refine_thread_.join();                                              // it has posted its last event
  refine_timings_.result_ms = refine_clock_.nsecsElapsed() / 1e6;
  refine_timings_.cancelled = result->cancelled;
  refine_timings_.contact_source = result->contact_source;
  refine_timings_.error = error.toStdString();
  if (!error.isEmpty()) {
    Status(tr("refine failed: %1").arg(error));
  } else if (result->cancelled) {
    Status(tr("refine cancelled after %1 of %2 iterations; the pose is unchanged")
               .arg(refine_timings_.iterations)
               .arg(refine_timings_.total));
  } else if (scene_) {
    // optimised (world) = delta · initial (world): back in the body frame.
    const geometry::Sim3 refined =
        scene_->world_from_body.Inverse() * result->delta * scene_->world_from_body * refine_from_;
    if (!refined.IsValid()) {
      Status(tr("refine gave an invalid pose; nothing changed"));
    } else {
      candidate_ = refined;
      cv::Mat silhouette;
      ComputeIoU(refined, candidate_readout_, silhouette);
      ComputeMetrics(refined, candidate_readout_);
      DrawOverlay();
      RenderNovelViews();
      UpdateReadoutLabel();
      Status(tr("refined in %1 s (first progress after %2 ms, contact region %3): object IoU %4 → %5; accept "
                "Ctrl+Return, discard Esc")
                 .arg(refine_timings_.result_ms / 1000, 0, 'f', 2)
                 .arg(refine_timings_.first_progress_ms, 0, 'f', 0)
                 .arg(Q(result->contact_source))
                 .arg(readout_.object_iou, 0, 'f', 4)
                 .arg(candidate_readout_.object_iou, 0, 'f', 4));
    }
  }
  UpdateRefineUi();
}

void AlignWindow::CancelRefine() {
  if (!refine_running()) return;
  refine_cancel_.Cancel();
  Status(tr("cancelling the refine…"));
}

void AlignWindow::StopRefine() {
  if (!refine_running()) return;
  refine_cancel_.Cancel();
  refine_thread_.join();
  ++refine_generation_;  // its queued events are ignored
  refine_timings_.cancelled = true;
  refine_timings_.result_ms = refine_clock_.nsecsElapsed() / 1e6;
  if (refine_progress_) UpdateRefineUi();
}

void AlignWindow::AcceptCandidate() {
  if (!candidate_) return;
  const geometry::Sim3 refined = *candidate_;
  candidate_.reset();
  SetPose(refined);  // one undoable step; redraws without the candidate
  RenderNovelViews();
  UpdateRefineUi();
  Status(tr("accepted the refined pose (Ctrl+Z undoes it; Ctrl+S saves)"));
}

void AlignWindow::DiscardCandidate() {
  if (!candidate_) return;
  candidate_.reset();
  if (scene_) {
    DrawOverlay();
    RenderNovelViews();
    UpdateReadoutLabel();
  }
  UpdateRefineUi();
  Status(tr("discarded the refined pose"));
}

void AlignWindow::UpdateRefineUi() {
  const bool running = refine_running();
  refine_button_->setText(running ? tr("Cancel") : tr("Refine"));
  refine_button_->setEnabled(scene_.has_value() && !options_.review);
  accept_candidate_->setEnabled(candidate_.has_value());
  discard_candidate_->setEnabled(candidate_.has_value());
  if (!running && !candidate_) {
    refine_progress_->setRange(0, 1);
    refine_progress_->setValue(0);
  }
  // Iterations while it runs and for the candidate it made; idle it says so ("0 / 1" read as a
  // refine under way).
  refine_progress_->setFormat(running || candidate_ ? tr("%v / %m") : tr("idle (Ctrl+R)"));
}

QStringList AlignWindow::CannotAnnotateReasons() {
  return {tr("the object is hidden or cut off in the photo"), tr("the object mesh does not match the photo"),
          tr("the human mesh does not match the photo"), tr("the masks are wrong"),
          tr("unclear which object is meant")};
}

void AlignWindow::AskCannotAnnotate() {
  if (!scene_) return;
  const auto current = cannot_annotate();
  QStringList reasons = CannotAnnotateReasons();
  int index = 0;
  if (current) {
    index = static_cast<int>(reasons.indexOf(Q(current->reason)));
    if (index < 0) {
      reasons.prepend(Q(current->reason));
      index = 0;
    }
  }
  bool ok = false;
  const QString reason = QInputDialog::getItem(this, tr("Cannot annotate"),
                                               tr("Why can this sample not be aligned? (pick one or write your own)"),
                                               reasons, index, true, &ok);
  if (ok) MarkCannotAnnotate(reason);
}

void AlignWindow::SetAutosaveText(const QString& text) { autosave_label_->setText(text); }

void AlignWindow::Status(const QString& text) {
  last_status_ = text;
  statusBar()->showMessage(text);
}

}  // namespace hoi::align
