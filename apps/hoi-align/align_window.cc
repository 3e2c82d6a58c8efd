#include "align_window.h"

#include <QCloseEvent>
#include <QElapsedTimer>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QMenuBar>
#include <QMouseEvent>
#include <QPushButton>
#include <QStatusBar>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <any>
#include <cmath>
#include <limits>

#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/gui/annotation_window.h"
#include "hoi/gui/review_panel.h"
#include "hoi/gui/queue_scorer.h"
#include "hoi/gui/scene_prefetcher.h"
#include "hoi/geometry/mesh_query.h"
#include "hoi/metrics/collision.h"
#include "hoi/metrics/contact.h"
#include "hoi/metrics/object_pose.h"
#include "hoi/metrics/projection.h"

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
    if (e->type() == QEvent::MouseButtonRelease && down_ &&
        static_cast<QMouseEvent*>(e)->button() == Qt::LeftButton) {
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

// The queue's ordering figure: human+object IoU of the starting pose, at 256 px.
double StartIoU(const store::AnnotationStore& store, const std::string& sample) {
  const gui::SampleScene sc = gui::LoadSampleScene(store, sample, StagePreference());
  const camera::PinholeCamera small = sc.camera.Rescaled(256);
  cv::Mat hm, om;
  cv::resize(sc.person_mask, hm, cv::Size(small.width, small.height), 0, 0, cv::INTER_NEAREST);
  cv::resize(sc.object_mask, om, cv::Size(small.width, small.height), 0, 0, cv::INTER_NEAREST);
  return metrics::ComputeProjectionIoU(small, sc.human, sc.ObjectInWorld(sc.ObjectPose()), hm, om).human_object;
}

}  // namespace

AlignWindow::AlignWindow(const AlignOptions& options, QWidget* parent)
    : QMainWindow(parent), options_(options), decimation_cache_(gui::DecimationCache::ForStore(options.store)) {
  store_ = gui::OpenStoreForAnnotator(options_.store, options_.annotator, "hoi-align");
  part_map_ = gui::ReadPartMapIfGiven(options_.part_map);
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
  setWindowTitle(QStringLiteral("hoi-align — %1 — %2").arg(Q(options_.store.filename().string()), Q(options_.annotator)));
  // The figures kept from earlier launches order the queue at once; the scorer checks them
  // against the store and computes the missing and stale ones in the background.
  for (const auto& [name, score] : store_->QueueScores(kTask)) iou_cache_[name] = score.value;
  queue_->Reload();
  StartScoring();
}

AlignWindow::~AlignWindow() {
  // The pose in progress goes to the draft before anything closes.
  if (draft_dirty_) WriteDraft();
  // Release the lease while the store is still open (children die after the members).
  gui::CloseQueueQuietly(queue_);
}

void AlignWindow::closeEvent(QCloseEvent* event) {
  FlushUpdates();
  QMainWindow::closeEvent(event);
}

void AlignWindow::BuildUi() {
  // A reviewer's leases are of their own task: reviewing never blocks an annotator.
  queue_ = gui::MakeDockedQueue(this, store_.get(), options_.review ? kReviewTask : kTask, Q(options_.annotator),
                               options_.lease,
                               [this](const std::vector<store::Sample>& s) { return StatesOf(s); },
                               tr("Samples (lowest human+object IoU first)"));
  if (!options_.all_samples) {
    store::SampleFilter f;
    f.passed_filtering = true;
    queue_->SetBaseFilter(f);
  }
  queue_->SetOrder([this](std::vector<store::Sample>& s) { OrderQueue(s); });
  queue_->SetReviewTask(kTask, options_.review);
  review_ = new gui::ReviewPanel(this, store_.get(), queue_, kTask, Q(options_.annotator), options_.review);
  connect(review_, &gui::ReviewPanel::message, this, [this](const QString& m) { Status(m); });
  connect(queue_, &gui::SampleQueue::sampleOpened, this, [this](const QString& n) { LoadSample(n); });
  connect(queue_, &gui::SampleQueue::sampleClosed, this, [this] { FlushUpdates(); });
  connect(queue_, &gui::SampleQueue::message, this, [this](const QString& m) { Status(m); });

  auto* central = new QWidget(this);
  setCentralWidget(central);
  main_view_ = new gui::ImageView(central);
  main_view_->SetCaption(tr("photo: human (orange) and object (cyan)"));
  auto* novel_row = new QHBoxLayout;
  const char* captions[] = {"side", "top", "back"};
  for (int i = 0; i < 3; ++i) {
    novel_[i] = new gui::ImageView(central);
    novel_[i]->SetCaption(tr("%1 view (drag to move the object)").arg(captions[i]));
    novel_[i]->setObjectName(QStringLiteral("novel_%1").arg(captions[i]));
    novel_[i]->installEventFilter(new DragFilter(
        novel_[i], [this, i] { BeginDrag(i); }, [this, i](const QPointF& a, const QPointF& b) { DragInView(i, a, b); },
        [this, i] { EndDrag(i); }));
    novel_row->addWidget(novel_[i]);
  }
  auto* left = new QVBoxLayout;
  left->addWidget(main_view_, 3);
  left->addLayout(novel_row, 2);

  // Controls.
  auto* controls = new QVBoxLayout;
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
  const char* field_names[] = {"t x (m)", "t y (m)", "t z (m)", "axis-angle x (°)", "axis-angle y (°)",
                               "axis-angle z (°)", "scale"};
  for (int i = 0; i < 7; ++i) {
    fields_[i] = new QDoubleSpinBox(numbers);
    fields_[i]->setRange(i < 3 ? -1000 : (i < 6 ? -360 : 0.001), i < 3 ? 1000 : (i < 6 ? 360 : 1000));
    fields_[i]->setDecimals(i < 3 ? 4 : (i < 6 ? 3 : 5));
    fields_[i]->setKeyboardTracking(false);
    connect(fields_[i], &QDoubleSpinBox::valueChanged, this, [this] { if (!updating_fields_) ApplyFields(); });
    nl->addRow(tr(field_names[i]), fields_[i]);
  }
  controls->addWidget(numbers);

  auto* actions = new QHBoxLayout;
  auto* undo = new QPushButton(tr("Undo"), central);
  auto* redo = new QPushButton(tr("Redo"), central);
  auto* reset = new QPushButton(tr("Reset"), central);
  auto* save = new QPushButton(tr("Save (Ctrl+S)"), central);
  connect(undo, &QPushButton::clicked, this, [this] { Undo(); });
  connect(redo, &QPushButton::clicked, this, [this] { Redo(); });
  connect(reset, &QPushButton::clicked, this, [this] { ResetPose(); });
  connect(save, &QPushButton::clicked, this, [this] { Save(); });
  for (QPushButton* b : {undo, redo, reset, save}) actions->addWidget(b);
  controls->addLayout(actions);
  // "Cannot annotate": a flag with a reason, shown while set, cleared by its button.
  auto* flag_row = new QHBoxLayout;
  auto* cannot = new QPushButton(tr("Cannot annotate…"), central);
  cannot->setObjectName("cannot_annotate");
  clear_flag_ = new QPushButton(tr("Clear flag"), central);
  clear_flag_->setObjectName("clear_cannot_annotate");
  clear_flag_->setEnabled(false);
  connect(cannot, &QPushButton::clicked, this, [this] {
    if (!scene_) return;
    const auto current = cannot_annotate();
    bool ok = false;
    const QString reason = QInputDialog::getText(this, tr("Cannot annotate"),
                                                 tr("Why can this sample not be aligned? (required)"),
                                                 QLineEdit::Normal, current ? Q(current->reason) : QString(), &ok);
    if (ok) MarkCannotAnnotate(reason);
  });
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
  readout_label_->setWordWrap(true);
  readout_label_->setStyleSheet("font-family: monospace; font-size: 12pt;");
  pose_label_ = new QLabel(central);
  pose_label_->setWordWrap(true);
  readout_label_->setMinimumHeight(3 * readout_label_->fontMetrics().height() + 8);
  left->addWidget(readout_label_);  // under the novel views, where there is room
  controls->addWidget(pose_label_);
  controls->addStretch(1);

  auto* layout = new QHBoxLayout(central);
  layout->addLayout(left, 3);
  layout->addLayout(controls, 1);

  auto* settings = menuBar()->addMenu(tr("&Settings"));
  settings->addAction(tr("Keyboard shortcuts…"), this, [this] { shortcuts_->ShowSettingsDialog(); });
  scoring_label_ = new QLabel(this);
  statusBar()->addPermanentWidget(scoring_label_);
  statusBar()->showMessage(tr("F1: keyboard shortcuts"));
  main_view_->setFocusPolicy(Qt::StrongFocus);
  for (gui::ImageView* v : novel_) v->setFocusPolicy(Qt::StrongFocus);
  resize(1500, 950);
}

void AlignWindow::BindShortcuts() {
  shortcuts_ = new gui::ShortcutManager(this);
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
  s->Add("reset", tr("Reset to the starting pose"), QKeySequence(Qt::CTRL | Qt::Key_Backspace), [this] { ResetPose(); });
  // Return saves only from the photo and the novel views: in the jump box, a pose field or a
  // combo it does what that widget does.
  const QList<QWidget*> canvas = {main_view_, novel_[0], novel_[1], novel_[2]};
  s->Add("save", tr("Save the fine pose"), QKeySequence(Qt::CTRL | Qt::Key_S), [this] { Save(); });
  s->Add("save_return", tr("Save the fine pose (on the photo or a view)"), QKeySequence(Qt::Key_Return),
         [this] { Save(); }, canvas);
  s->Add("save_enter", tr("Save the fine pose (keypad, on the photo or a view)"), QKeySequence(Qt::Key_Enter),
         [this] { Save(); }, canvas);
  s->Add("toggle_axes", tr("Camera / object axes"), QKeySequence(Qt::Key_X),
         [this] { axes_->setCurrentIndex(1 - axes_->currentIndex()); });
  s->Add("toggle_wire", tr("Show/hide wireframes"), QKeySequence(Qt::Key_G), [this] { show_wire_->toggle(); });
  s->Add("toggle_silhouette", tr("Show/hide silhouettes"), QKeySequence(Qt::Key_T), [this] { show_silhouette_->toggle(); });
  s->Add("next", tr("Next sample"), QKeySequence(Qt::Key_PageDown), [this] { queue_->Navigate(+1); });
  s->Add("previous", tr("Previous sample"), QKeySequence(Qt::Key_PageUp), [this] { queue_->Navigate(-1); });
  s->Add("next_unannotated", tr("Next unannotated sample"), QKeySequence(Qt::Key_N), [this] { queue_->Navigate(+1, true); });
  s->Add("settings", tr("Keyboard shortcut settings"), QKeySequence(Qt::CTRL | Qt::Key_Comma),
         [this] { shortcuts_->ShowSettingsDialog(); });
  review_->BindShortcuts(s);
}

double AlignWindow::step(Op op, bool coarse) const {
  const int i = static_cast<int>(op);
  const double v = (coarse ? coarse_steps_[i] : fine_steps_[i])->value();
  switch (op) {
    case Op::kTranslate: return v / 100.0;        // cm → m
    case Op::kRotate: return v * M_PI / 180.0;    // ° → rad
    case Op::kScale: return v / 100.0;            // % → fraction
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
    const auto it = iou_cache_.find(s.name);
    const QString iou = it == iou_cache_.end() ? QString() : QStringLiteral("IoU %1").arg(it->second, 0, 'f', 3);
    st.status = iou;
    if (const auto f = fine.find(s.name); f != fine.end()) {
      st.done = true;
      st.annotator = Q(f->second.author.annotator);
      st.status = iou + tr(" · fine by %1").arg(st.annotator);
    }
    // A "cannot annotate" flag counts as done (next unannotated skips it).
    if (const auto f = flags.find(s.name); f != flags.end()) {
      st.done = true;
      st.annotator = Q(f->second.annotator);
      st.status = iou + tr(" · cannot annotate: %1").arg(Q(f->second.reason));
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
    hint = tr("no sample has passed filtering (human and object both \"pass\"): decide samples in hoi-filter "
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
  p->human_silhouette = sc.human.NumVertices() ? camera::Rasterize(sc.camera, sc.human).silhouette
                                               : cv::Mat::zeros(sc.photo.size(), CV_8UC1);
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
  const mesh::SurfaceSamples object_samples = mesh::SampleSurface(sc.object_canonical, options.collision_samples, 20250602);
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
  // metrics are moot now.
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
  QString note = sc.pose_stage.empty() ? tr("no pose yet: identity") : tr("starting from stage %1").arg(Q(sc.pose_stage));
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
  const mesh::TriangleMesh obj_start = sc.ObjectInWorld(pose_);
  const camera::Bounds b = camera::MeshBounds({&sc.human, &obj_start});
  for (int i = 0; i < 3; ++i) {
    novel_cameras_[i] = camera::NovelViewCamera(static_cast<camera::NovelView>(i), b, options_.novel_view_size,
                                                options_.novel_view_size);
  }
  pose_label_->setText(note);
  UpdateFlagUi();
  Update();
  FlushUpdates();  // a freshly opened sample shows everything at once
  draft_dirty_ = false;  // nothing changed yet (a restored draft is already on disk)
  autosave_timer_.stop();
  shown_ = name;
  Status(tr("opened %1 (%2)").arg(name, note));
  PrefetchNeighbours(name);
}

void AlignWindow::PrefetchNeighbours(const QString& name) { prefetcher_->Want(queue_->Neighbours(name)); }

void AlignWindow::ComputeIoU(const geometry::Sim3& pose) {
  QElapsedTimer timer;
  timer.start();
  const gui::SampleScene& sc = *scene_;
  const mesh::TriangleMesh obj = sc.ObjectInWorld(pose);
  camera::RasterOptions ro;
  ro.num_threads = 0;
  ro.compute_barycentric = false;  // the silhouette is all the IoU needs
  // Rasterized only over the object's projected bounding box (the same pixel centres, the
  // principal point shifted by whole pixels; only a centre lying within rounding error, about
  // 1e-12 px, of an edge could be decided differently), then placed in a photo-sized mask.
  const std::optional<cv::Rect> roi = ProjectedBounds(sc.camera, obj.vertices, 1);
  if (!roi) {
    object_silhouette_ = camera::Rasterize(sc.camera, obj, ro).silhouette;
  } else {
    object_silhouette_ = cv::Mat::zeros(sc.camera.height, sc.camera.width, CV_8UC1);
    if (roi->area() > 0) camera::Rasterize(Cropped(sc.camera, *roi), obj, ro).silhouette.copyTo(object_silhouette_(*roi));
  }
  const metrics::ProjectionIoU iou =
      metrics::ProjectionIoUFromSilhouettes(human_silhouette_, object_silhouette_, sc.person_mask, sc.object_mask);
  readout_.object_iou = iou.object;
  readout_.human_object_iou = iou.human_object;
  readout_.iou_ms = timer.nsecsElapsed() / 1e6;
  readout_.ms = readout_.iou_ms + readout_.metrics_ms;
}

void AlignWindow::ComputeMetrics(const geometry::Sim3& pose) {
  QElapsedTimer timer;
  timer.start();
  const gui::SampleScene& sc = *scene_;
  const double size = canonical_size_ * pose.scale;
  const geometry::Sim3 cam_from_object = sc.world_from_body * pose;
  readout_.collision = collision_ ? collision_->Evaluate(cam_from_object, size).value : 0.0;
  readout_.contact = -1;
  if (part_map_ && !contact_parts_.empty() && part_map_->part_of_vertex.size() == sc.human.NumVertices()) {
    // Human vertices in the canonical object frame; distances there scale by the pose scale.
    const geometry::Points in_canonical = cam_from_object.Inverse().Apply(sc.human.vertices);
    readout_.contact =
        metrics::ContactDistance(in_canonical, *part_map_, contact_parts_, *object_query_, pose.scale, size).value;
  }
  readout_.metrics_pending = false;
  readout_.metrics_ms = timer.nsecsElapsed() / 1e6;
  readout_.ms = readout_.iou_ms + readout_.metrics_ms;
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
  // wireframe, object wireframe. Only the object's layers change with the pose.
  const gui::SampleScene& sc = *scene_;
  const int key = (show_silhouette_->isChecked() ? 1 : 0) | (show_wire_->isChecked() ? 2 : 0) |
                  (show_human_->isChecked() ? 4 : 0);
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
  if (show_object_->isChecked() && show_wire_->isChecked()) {
    // Drawn into the wireframe mesh's projected bounding box only (DrawWireframe rasterizes
    // its own depth buffer over the image it is given).
    const mesh::TriangleMesh wire = object_wire_canonical_.Transformed(sc.world_from_body * pose_);
    const std::optional<cv::Rect> roi = ProjectedBounds(sc.camera, wire.vertices, 1);
    if (!roi) {
      camera::DrawWireframe(img, sc.camera, wire, cv::Vec3b(40, 230, 255));
    } else if (roi->area() > 0) {
      cv::Mat sub = img(*roi);
      camera::DrawWireframe(sub, Cropped(sc.camera, *roi), wire, cv::Vec3b(40, 230, 255));
    }
  }
  main_view_->SetImage(img);
}

void AlignWindow::RenderNovelViews() {
  const gui::SampleScene& sc = *scene_;
  renderer_->SetTransform(1, sc.world_from_body * pose_);
  renderer_->SetVisible(0, show_human_->isChecked());
  renderer_->SetVisible(1, show_object_->isChecked());
  for (int i = 0; i < 3; ++i) novel_[i]->SetImage(renderer_->Render(novel_cameras_[i]));
}

void AlignWindow::Update() {
  if (!scene_) return;
  QElapsedTimer timer;
  timer.start();
  ComputeIoU(pose_);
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
  ComputeMetrics(pose_);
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
  const QString pending = readout_.metrics_pending ? QStringLiteral(" …") : QString();
  // Collision and contact are fractions of the object's size (metrics::CollisionEvaluator, ContactDistance).
  return QStringLiteral("object IoU %1   human+object IoU %2   collision %3 × object size%5   contact %4\n"
                        "(IoU %6 ms, collision+contact %7 ms, views %8 ms)")
      .arg(readout_.object_iou, 0, 'f', 4)
      .arg(readout_.human_object_iou, 0, 'f', 4)
      .arg(readout_.collision, 0, 'f', 4)
      .arg(readout_.contact < 0 ? QStringLiteral("— (no parts)")
                                : QString::number(readout_.contact, 'f', 4) + QStringLiteral(" × object size") + pending)
      .arg(pending)
      .arg(readout_.iou_ms, 0, 'f', 1)
      .arg(readout_.metrics_ms, 0, 'f', 1)
      .arg(timings_.views_ms, 0, 'f', 1);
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
    } else {
      fs::create_directories(draft.parent_path());
      WriteJsonFile(draft, {{"sample", scene_->sample.name},
                            {"annotator", options_.annotator},
                            {"object_from_canonical", store::Sim3ToJson(pose_)}});
    }
  } catch (const std::exception& e) {
    Status(tr("autosave failed: %1").arg(e.what()));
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
  try {
    if (!queue_->RenewLease()) {
      Status(tr("not saved: the lease on %1 is lost").arg(Q(n)));
      return;
    }
    const auto id = gui::WriteWithConfirmation(this, *store_, n, store::ResultKind::kPose, options_.annotator,
                                               seen_pose_id_, [&] {
                                                 return store_->AddPose(n, store::kStageFine, pose_,
                                                                        store::Author::Annotator(options_.annotator),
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
    scene_->pose = store_->LatestPose(n, store::kStageFine, scene_->mesh_version);
    scene_->pose_stage = store::kStageFine;
    std::error_code ec;
    fs::remove(DraftPath(Q(n)), ec);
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
    flag_label_->setText(tr("⚠ cannot annotate: %1 (%2, %3)").arg(Q(flag->reason), Q(flag->annotator), Q(flag->created_at)));
    flag_label_->show();
  } else {
    flag_label_->clear();
    flag_label_->hide();
  }
}

void AlignWindow::Status(const QString& text) {
  last_status_ = text;
  statusBar()->showMessage(text);
}

}  // namespace hoi::align
