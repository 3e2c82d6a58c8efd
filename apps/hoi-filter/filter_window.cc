#include "filter_window.h"

#include <QApplication>
#include <QDateTime>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QMenuBar>
#include <QMessageBox>
#include <QScreen>
#include <QScrollArea>
#include <QStatusBar>
#include <QStringList>
#include <QVBoxLayout>
#include <algorithm>
#include <any>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <set>

#include "hoi/body/smplx_model.h"
#include "hoi/camera/rasterizer.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/gui/annotation_window.h"
#include "hoi/gui/qt_image.h"
#include "hoi/gui/review_panel.h"
#include "hoi/gui/scene_prefetcher.h"
#include "hoi/image/image.h"
#include "hoi/image/mask_assist.h"
#include "hoi/store/object_meshes.h"
#include "hoi/store/sample_masks.h"

namespace hoi::filter {

namespace fs = std::filesystem;
using store::Decision;
using store::DecisionTarget;

namespace {

constexpr const char* kTask = "filter";
constexpr const char* kReviewTask = "filter-review";  // the reviewers' leases

// Stages whose pose the object screen shows, by preference (of the shown mesh version); `input`
// is where import-object placed a new reconstruction before hoi-coarse ran.
std::vector<std::string> ObjectStages() {
  return {store::kStageCoarse,    store::kStageFine,    store::kStageGroundTruth,
          store::kStageOptimized, store::kStageBlender, store::kStageInput};
}

QString Q(const std::string& s) { return QString::fromStdString(s); }

QString DecisionText(const std::optional<store::DecisionRecord>& d) {
  if (!d) return QStringLiteral("—");
  return Q(store::ToString(d->decision));
}

// A screen in a scroll area: the window can get smaller than the screen's controls (1280×720,
// QT_SCALE_FACTOR=2); scroll bars appear instead of controls leaving the window.
QWidget* Scrollable(QWidget* page) {
  auto* area = new QScrollArea;
  area->setWidget(page);
  area->setWidgetResizable(true);
  area->setFrameShape(QFrame::NoFrame);
  return area;
}

QPushButton* Button(const QString& text, QWidget* parent, const QString& tip = {}) {
  auto* b = new QPushButton(text, parent);
  b->setToolTip(tip);
  b->setMinimumHeight(30);
  return b;
}

}  // namespace

FilterWindow::FilterWindow(const FilterOptions& options, QWidget* parent)
    : QMainWindow(parent),
      options_(options),
      decimation_cache_(gui::DecimationCache::ForStore(options.store)),
      store_(gui::OpenStoreForAnnotator(options_.store, options_.annotator, "hoi-filter")),
      part_maps_(store_.get(), options_.part_map, options_.smplx_model, QStringLiteral("hoi-filter")) {
  renderer_ = std::make_unique<render::OffscreenRenderer>();
  renderer_->SetBackground({40, 40, 40});
  prefetcher_ = new gui::ScenePrefetcher(
      options_.store, ObjectStages(),
      [o = options_, c = decimation_cache_](const gui::SampleScene& sc) { return Prepare(sc, o, c); }, this);
  full_views_timer_.setSingleShot(true);
  full_views_timer_.setInterval(0);
  connect(&full_views_timer_, &QTimer::timeout, this, [this] {
    if (scene_) UpdateObjectViews();
  });
  BuildUi();
  BindShortcuts();
  setWindowTitle(
      QStringLiteral("hoi-filter — %1 — %2").arg(Q(options_.store.filename().string()), Q(options_.annotator)));
  queue_->Reload();
}

FilterWindow::~FilterWindow() {
  // The assist's worker uses nothing of the window but posts to it: stop it first.
  assist_cancel_.Cancel();
  if (assist_thread_.joinable()) assist_thread_.join();
  // Release the lease while the store is still open (children die after the members).
  gui::CloseQueueQuietly(queue_);
}

void FilterWindow::BuildUi() {
  // A reviewer's leases are of their own task: reviewing never blocks an annotator.
  queue_ = gui::MakeDockedQueue(
      this, store_.get(), options_.review ? kReviewTask : kTask, Q(options_.annotator), options_.lease,
      [this](const std::vector<store::Sample>& s) { return StatesOf(s); }, tr("Samples"));
  connect(queue_, &gui::SampleQueue::sampleOpened, this, [this](const QString& n) { LoadSample(n); });
  connect(queue_, &gui::SampleQueue::message, this, [this](const QString& m) { Status(m); });
  queue_->SetReviewTask(kTask, options_.review);
  review_ = new gui::ReviewPanel(this, store_.get(), queue_, kTask, Q(options_.annotator), options_.review);
  connect(review_, &gui::ReviewPanel::message, this, [this](const QString& m) { Status(m); });

  tabs_ = new QTabWidget(this);
  setCentralWidget(tabs_);

  // --- human check
  {
    auto* page = new QWidget(tabs_);
    human_view_ = new gui::ImageView(page);
    human_view_->setObjectName(QStringLiteral("human_photo"));
    human_opacity_ = new QSlider(Qt::Horizontal, page);
    human_opacity_->setRange(0, 100);
    human_opacity_->setValue(60);
    human_toggle_ = new QCheckBox(tr("show human (H)"), page);
    human_toggle_->setChecked(true);
    human_decision_ = new QLabel(page);
    human_decision_->setTextFormat(Qt::RichText);
    auto* pass = Button(tr("Pass (P)"), page);
    auto* del = Button(tr("Delete (Del)"), page);
    // The decision and its history on a row of their own, wrapped: a long history never widens
    // the screen (640 logical pixels at QT_SCALE_FACTOR=2).
    human_decision_->setWordWrap(true);
    human_decision_->setObjectName(QStringLiteral("human_decision"));
    auto* overlay = new QHBoxLayout;
    overlay->addWidget(human_toggle_);
    overlay->addWidget(new QLabel(tr("opacity"), page));
    overlay->addWidget(human_opacity_, 1);
    auto* decide = new QHBoxLayout;
    decide->addStretch(1);
    decide->addWidget(pass);
    decide->addWidget(del);
    auto* layout = new QVBoxLayout(page);
    layout->addWidget(human_view_, 1);
    layout->addWidget(human_decision_);
    layout->addLayout(overlay);
    layout->addLayout(decide);
    connect(human_opacity_, &QSlider::valueChanged, this, [this] { UpdateHumanView(); });
    connect(human_toggle_, &QCheckBox::toggled, this, [this] { UpdateHumanView(); });
    connect(pass, &QPushButton::clicked, this, [this] { Decide(DecisionTarget::kHuman, Decision::kPass); });
    connect(del, &QPushButton::clicked, this, [this] { Decide(DecisionTarget::kHuman, Decision::kDelete); });
    tabs_->addTab(Scrollable(page), tr("1 Human"));
  }
  // --- object check
  {
    auto* page = new QWidget(tabs_);
    six_views_ = new gui::ImageView(page);
    six_views_->SetCaption(tr("front · back · left / right · top · bottom"));
    object_crop_ = new gui::ImageView(page);
    object_crop_->SetCaption(tr("object in the photo"));
    object_mask_crop_ = new gui::ImageView(page);
    object_mask_crop_->SetCaption(tr("object mask"));
    object_decision_ = new QLabel(page);
    object_decision_->setTextFormat(Qt::RichText);
    object_decision_->setWordWrap(true);
    mesh_version_label_ = new QLabel(page);
    mesh_version_label_->setWordWrap(true);
    flip_button_ = Button(tr("Previous / new mesh version (V)"), page);
    auto* pass = Button(tr("Pass (P)"), page);
    auto* del = Button(tr("Delete (Del)"), page);
    auto* recon = Button(tr("Needs reconstruction (R)"), page);
    auto* right = new QVBoxLayout;
    right->addWidget(object_crop_, 1);
    right->addWidget(object_mask_crop_, 1);
    auto* views = new QHBoxLayout;
    views->addWidget(six_views_, 3);
    views->addLayout(right, 1);
    auto* controls = new QHBoxLayout;
    controls->addWidget(object_decision_, 1);
    controls->addWidget(pass);
    controls->addWidget(del);
    controls->addWidget(recon);
    auto* versions = new QHBoxLayout;
    versions->addWidget(mesh_version_label_, 1);
    versions->addWidget(flip_button_);
    auto* layout = new QVBoxLayout(page);
    layout->addLayout(views, 1);
    layout->addLayout(versions);
    layout->addLayout(controls);
    connect(flip_button_, &QPushButton::clicked, this, [this] { FlipMeshVersion(); });
    connect(pass, &QPushButton::clicked, this, [this] { Decide(DecisionTarget::kObject, Decision::kPass); });
    connect(del, &QPushButton::clicked, this, [this] { Decide(DecisionTarget::kObject, Decision::kDelete); });
    connect(recon, &QPushButton::clicked, this,
            [this] { Decide(DecisionTarget::kObject, Decision::kNeedsReconstruction); });
    tabs_->addTab(Scrollable(page), tr("2 Object"));
  }
  // --- mask editor
  {
    auto* page = new QWidget(tabs_);
    mask_canvas_ = new gui::MaskCanvas(page);
    brush_size_ = new QSlider(Qt::Horizontal, page);
    brush_size_->setRange(1, 200);
    brush_size_->setValue(static_cast<int>(mask_canvas_->brush_radius()));
    mask_opacity_ = new QSlider(Qt::Horizontal, page);
    mask_opacity_->setRange(0, 100);
    mask_opacity_->setValue(50);
    auto* brush = Button(tr("Brush (B)"), page);
    eraser_button_ = Button(tr("Eraser (Shift+B)"), page);
    eraser_button_->setCheckable(true);
    auto* undo = Button(tr("Undo (Ctrl+Z)"), page);
    auto* redo = Button(tr("Redo (Ctrl+Shift+Z)"), page);
    auto* reset = Button(tr("Reset"), page);
    auto* save = Button(tr("Save mask version (Ctrl+S)"), page);
    mask_label_ = new QLabel(page);
    // Mask assist (GrabCut): marks, run, accept/discard.
    assist_mark_button_ = Button(tr("Assist: mark object / background (M)"), page,
                                 tr("left button marks object (green), right button background (red); the mask is "
                                    "not changed"));
    assist_mark_button_->setCheckable(true);
    assist_run_button_ = Button(tr("Run assist (Ctrl+R)"), page,
                                tr("GrabCut from the current mask, the object box and the marks, in the "
                                   "background; shows a preview (Esc on the mask cancels)"));
    assist_progress_ = new QProgressBar(page);
    assist_progress_->setObjectName(QStringLiteral("assist_progress"));
    assist_progress_->setRange(0, 1);
    assist_progress_->setValue(0);
    assist_progress_->setFormat(tr("GrabCut"));
    assist_progress_->setMaximumWidth(160);
    assist_accept_button_ = Button(tr("Accept (Ctrl+Return)"), page);
    assist_discard_button_ = Button(tr("Discard (Esc)"), page);
    auto* assist_clear = Button(tr("Clear marks"), page);
    assist_accept_button_->setEnabled(false);
    assist_discard_button_->setEnabled(false);
    auto* assist = new QHBoxLayout;
    assist->addWidget(assist_mark_button_);
    assist->addWidget(assist_run_button_);
    assist->addWidget(assist_progress_);
    assist->addWidget(assist_accept_button_);
    assist->addWidget(assist_discard_button_);
    assist->addWidget(assist_clear);
    assist->addStretch(1);
    connect(assist_mark_button_, &QPushButton::toggled, this, [this](bool on) { SetMaskAssistMarking(on); });
    connect(assist_run_button_, &QPushButton::clicked, this,
            [this] { assist_running_ ? CancelMaskAssist() : (void)RunMaskAssist(); });
    connect(assist_accept_button_, &QPushButton::clicked, this, [this] { AcceptMaskAssist(); });
    connect(assist_discard_button_, &QPushButton::clicked, this, [this] { DiscardMaskAssist(); });
    connect(assist_clear, &QPushButton::clicked, mask_canvas_, &gui::MaskCanvas::ClearSeeds);
    connect(mask_canvas_, &gui::MaskCanvas::assistChanged, this, [this] {
      assist_accept_button_->setEnabled(mask_canvas_->has_preview());
      assist_discard_button_->setEnabled(mask_canvas_->has_preview());
      if (assist_mark_button_->isChecked() != mask_canvas_->seed_mode()) {
        assist_mark_button_->blockSignals(true);
        assist_mark_button_->setChecked(mask_canvas_->seed_mode());
        assist_mark_button_->blockSignals(false);
      }
    });
    auto* controls = new QHBoxLayout;
    controls->addWidget(brush);
    controls->addWidget(eraser_button_);
    controls->addWidget(new QLabel(tr("size [ ]"), page));
    controls->addWidget(brush_size_, 1);
    controls->addWidget(new QLabel(tr("overlay"), page));
    controls->addWidget(mask_opacity_, 1);
    controls->addWidget(undo);
    controls->addWidget(redo);
    controls->addWidget(reset);
    controls->addWidget(save);
    auto* layout = new QVBoxLayout(page);
    layout->addWidget(mask_canvas_, 1);
    layout->addLayout(controls);
    layout->addLayout(assist);
    layout->addWidget(mask_label_);
    connect(brush_size_, &QSlider::valueChanged, this, [this](int v) {
      if (std::lround(mask_canvas_->brush_radius()) != v) mask_canvas_->SetBrushRadius(v);
    });
    connect(mask_canvas_, &gui::MaskCanvas::brushRadiusChanged, this, [this](double r) {
      brush_size_->blockSignals(true);
      brush_size_->setValue(static_cast<int>(std::lround(r)));
      brush_size_->blockSignals(false);
    });
    connect(mask_opacity_, &QSlider::valueChanged, this, [this](int v) { mask_canvas_->SetOverlayOpacity(v / 100.0); });
    connect(brush, &QPushButton::clicked, this, [this] {
      mask_canvas_->SetEraser(false);
      eraser_button_->setChecked(false);
    });
    connect(eraser_button_, &QPushButton::toggled, this, [this](bool on) { mask_canvas_->SetEraser(on); });
    connect(undo, &QPushButton::clicked, mask_canvas_, &gui::MaskCanvas::Undo);
    connect(redo, &QPushButton::clicked, mask_canvas_, &gui::MaskCanvas::Redo);
    connect(reset, &QPushButton::clicked, mask_canvas_, &gui::MaskCanvas::ResetMask);
    connect(save, &QPushButton::clicked, this, [this] { SaveMask(); });
    connect(mask_canvas_, &gui::MaskCanvas::strokeFinished, this, [this] { OnStroke(); });
    tabs_->addTab(Scrollable(page), tr("3 Mask"));
  }
  // --- templates
  {
    auto* page = new QWidget(tabs_);
    templates_ = new QListWidget(page);
    templates_->setViewMode(QListView::IconMode);
    templates_->setIconSize(QSize(128, 128));
    templates_->setResizeMode(QListView::Adjust);
    templates_->setSpacing(8);
    template_label_ = new QLabel(page);
    auto* assign = Button(tr("Assign template (Ctrl+T)"), page);
    auto* controls = new QHBoxLayout;
    controls->addWidget(template_label_, 1);
    controls->addWidget(assign);
    auto* layout = new QVBoxLayout(page);
    layout->addWidget(templates_, 1);
    layout->addLayout(controls);
    connect(assign, &QPushButton::clicked, this, [this] { AssignSelectedTemplate(); });
    connect(templates_, &QListWidget::itemActivated, this, [this] { AssignSelectedTemplate(); });
    tabs_->addTab(Scrollable(page), tr("4 Template"));
  }
  // --- contacts
  {
    auto* page = new QWidget(tabs_);
    picker_ = new gui::PartPicker(page);
    contact_photo_ = new gui::ImageView(page);
    contact_label_ = new QLabel(page);
    contact_label_->setObjectName(QStringLiteral("contact_label"));
    contact_label_->setWordWrap(true);
    contact_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);  // the command to run can be copied
    auto* right = new QVBoxLayout;
    right->addWidget(contact_photo_, 1);
    right->addWidget(contact_label_);
    auto* layout = new QHBoxLayout(page);
    layout->addWidget(picker_, 3);
    layout->addLayout(right, 2);
    auto* confirm = confirm_contacts_ =
        Button(tr("Confirm contacts and go on (Return)"), page,
               tr("saves the ticked parts (none ticked: no contact) and opens the next step or sample "
                  "not done"));
    confirm->setObjectName(QStringLiteral("confirm_contacts"));
    right->addWidget(confirm);
    connect(confirm, &QPushButton::clicked, this, [this] { ConfirmContacts(); });
    connect(picker_, &gui::PartPicker::selectionChanged, this,
            [this](const std::vector<int>& parts) { OnContactsChanged(parts); });
    // The contact screen takes the keys (Return confirms) as soon as it is shown.
    page->setFocusPolicy(Qt::StrongFocus);
    contacts_page_ = Scrollable(page);
    tabs_->addTab(contacts_page_, tr("5 Contacts"));
    connect(tabs_, &QTabWidget::currentChanged, this, [this, page](int i) {
      if (i == kContacts) page->setFocus();
    });
  }
  auto* settings = menuBar()->addMenu(tr("&Settings"));
  settings->addAction(tr("Keyboard shortcuts…"), this, [this] { shortcuts_->ShowSettingsDialog(); });
  statusBar()->showMessage(tr("F1: keyboard shortcuts"));
  // Never larger than the screen (a 1280×720 laptop, or QT_SCALE_FACTOR=2 on a larger one).
  const QScreen* screen = QGuiApplication::primaryScreen();
  resize(screen ? QSize(1400, 900).boundedTo(screen->availableGeometry().size()) : QSize(1400, 900));
}

void FilterWindow::BindShortcuts() {
  // Default keys from the keymap both apps share (hoi/gui/keymap.h).
  shortcuts_ = new gui::ShortcutManager(this, gui::App::kFilter);
  auto* s = shortcuts_;
  s->Add("pass", tr("Pass (human or object, by screen)"), [this] { Pass(); });
  s->Add("delete", tr("Delete (human or object, by screen)"), [this] { Delete(); });
  s->Add("needs_reconstruction", tr("Object needs reconstruction"), [this] { NeedsReconstruction(); });
  s->Add("flip_mesh_version", tr("Object: show the previous / the new object mesh version"),
         [this] { FlipMeshVersion(); });
  s->Add("undo_decision", tr("Undo the last decision (pass/delete, mask version, template, contacts)"),
         [this] { UndoLastDecision(); });
  s->Add("toggle_human", tr("Show/hide the human overlay"), [this] { human_toggle_->toggle(); });
  s->Add("next", tr("Next sample"), [this] { queue_->Navigate(+1); });
  s->Add("previous", tr("Previous sample"), [this] { queue_->Navigate(-1); });
  s->Add("next_unfinished", tr("Next unfinished sample"), [this] { queue_->Navigate(+1, true); });
  for (int i = 0; i < 5; ++i) {
    s->Add(QStringLiteral("screen%1").arg(i + 1), tr("Screen %1").arg(tabs_->tabText(i)),
           [this, i] { tabs_->setCurrentIndex(i); });
  }
  s->Add("brush", tr("Mask: brush"), [this] {
    mask_canvas_->SetEraser(false);
    eraser_button_->setChecked(false);
  });
  s->Add("eraser", tr("Mask: eraser"), [this] { eraser_button_->setChecked(true); });
  s->Add("brush_smaller", tr("Mask: smaller brush"),
         [this] { mask_canvas_->SetBrushRadius(mask_canvas_->brush_radius() / 1.25); });
  s->Add("brush_larger", tr("Mask: larger brush"),
         [this] { mask_canvas_->SetBrushRadius(mask_canvas_->brush_radius() * 1.25); });
  s->Add("mask_undo", tr("Mask: undo stroke (or accepted assist)"), [this] { mask_canvas_->Undo(); });
  s->Add("mask_redo", tr("Mask: redo stroke"), [this] { mask_canvas_->Redo(); });
  s->Add("mask_save", tr("Mask: save as a new version"), [this] { SaveMask(); });
  s->Add("mask_assist_mark", tr("Mask assist: mark object (left) / background (right) on or off"),
         [this] { assist_mark_button_->toggle(); });
  s->Add("mask_assist_run", tr("Mask assist: run GrabCut, show the preview"), [this] { RunMaskAssist(); });
  s->Add("mask_assist_accept", tr("Mask assist: accept the preview (one undo step)"), [this] { AcceptMaskAssist(); });
  s->Add("mask_assist_discard", tr("Mask assist: cancel the running assist / discard the preview (on the mask)"),
         [this] { assist_running_ ? CancelMaskAssist() : DiscardMaskAssist(); }, {mask_canvas_});
  s->Add("assign_template", tr("Assign the selected template"), [this] { AssignSelectedTemplate(); });
  s->Add("contacts_confirm", tr("Contacts: confirm the set (none ticked: no contact), save, go on"),
         [this] { ConfirmContacts(); }, {contacts_page_});
  s->Add("contacts_confirm_enter", tr("Contacts: confirm the set, save, go on (keypad)"), [this] { ConfirmContacts(); },
         {contacts_page_});
  s->Add("settings", tr("Keyboard shortcut settings"), [this] { shortcuts_->ShowSettingsDialog(); });
  gui::BindQueueDockKey(s, this);
  review_->BindShortcuts(s);
}

bool FilterWindow::OpenFirst() {
  return gui::OpenFirstSample(
      *queue_, options_.review ? tr("no sample has a finished filter result (every step done) to review yet")
                               : tr("the store has no samples (or none assigned to %1): import some with hoi-store "
                                    "import")
                                     .arg(Q(options_.annotator)));
}

void FilterWindow::ShowScreen(Screen screen) { tabs_->setCurrentIndex(static_cast<int>(screen)); }

std::vector<gui::SampleState> FilterWindow::StatesOf(const std::vector<store::Sample>& samples) const {
  // The whole list: five bulk queries; one sample (after a decision): its own records.
  std::map<std::string, store::DecisionRecord> human, object;
  std::map<std::string, int> versions;
  std::set<std::string> masked, contacted;
  if (samples.size() == 1) {
    const std::string& n = samples[0].name;
    if (auto d = store_->LatestDecision(n, DecisionTarget::kHuman)) human.emplace(n, *d);
    if (auto d = store_->LatestDecision(n, DecisionTarget::kObject)) object.emplace(n, *d);
    versions.emplace(n, store::LatestMeshVersion(*store_, n));
    if (store_->LatestMask(n, "object")) masked.insert(n);
    if (store_->LatestAnnotatedContactParts(n)) contacted.insert(n);
  } else {
    human = store_->LatestDecisions(DecisionTarget::kHuman);
    object = store_->LatestDecisions(DecisionTarget::kObject);
    versions = store_->LatestMeshVersions();
    masked = store_->SamplesWithMask("object");
    contacted = store_->SamplesWithAnnotatedContacts();
  }
  const auto find = [](const std::map<std::string, store::DecisionRecord>& m, const std::string& n) {
    const auto it = m.find(n);
    return it == m.end() ? std::optional<store::DecisionRecord>() : std::optional<store::DecisionRecord>(it->second);
  };
  std::vector<gui::SampleState> out;
  out.reserve(samples.size());
  for (const store::Sample& s : samples) {
    const auto h = find(human, s.name), o = find(object, s.name);
    gui::SampleState& st = out.emplace_back();
    // Every step (store::FilterStepsDone): a sample kept needs its mask saved and its contacts.
    const auto decision = [](const std::optional<store::DecisionRecord>& d) {
      return d ? std::optional(d->decision) : std::nullopt;
    };
    const bool mask = masked.count(s.name) > 0, contacts = contacted.count(s.name) > 0;
    st.done = store::FilterStepsDone(decision(h), decision(o), mask, contacts);
    st.status = QStringLiteral("H:%1 O:%2").arg(DecisionText(h), DecisionText(o));
    if (!st.done && h && o) {
      QStringList left;
      if (!mask) left << tr("mask");
      if (!contacts) left << tr("contacts");
      st.status += tr(" · to do: %1").arg(left.join(", "));
    }
    if (const auto v = versions.find(s.name); v != versions.end() && v->second >= 2) {
      st.status += QStringLiteral(" mesh v%1").arg(v->second);
    }
    if (h || o) {
      const QString last = Q((o && (!h || o->created_at >= h->created_at)) ? o->annotator : h->annotator);
      st.status += tr(" · by %1").arg(last);
      if (st.done) st.annotator = last;
    }
  }
  return out;
}

fs::path FilterWindow::DraftPath(const QString& sample) const {
  QString flat = sample;
  flat.replace('/', "__");
  const fs::path dir = store::LocalDir(options_.store, "drafts");
  return dir / (flat.toStdString() + "." + options_.annotator + ".object_mask.png");
}

std::any FilterWindow::Prepare(const gui::SampleScene& sc, const FilterOptions& options,
                               const gui::DecimationCache& cache) {
  auto p = std::make_shared<Prepared>();
  // Human overlay: shaded render and its silhouette, blended on opacity changes.
  if (sc.human.NumVertices() > 0) {
    p->human_shaded = camera::RenderShaded(sc.camera, {&sc.human}, sc.photo, {cv::Vec3b(230, 190, 150)}, 1.0);
    p->human_silhouette = camera::Rasterize(sc.camera, sc.human).silhouette;
  }
  const int max_vertices = options.six_view_preview_max_vertices;
  if (max_vertices > 0 && sc.object_canonical.NumVertices() > max_vertices) {
    p->object_preview = cache.Decimated(sc.object_canonical, max_vertices);
  }
  return p;
}

bool FilterWindow::prefetch_pending() const { return prefetcher_->pending(); }

void FilterWindow::LoadSample(const QString& name) {
  full_views_timer_.stop();
  CancelMaskAssist();  // a result for the sample being left is dropped, never applied to this one
  std::shared_ptr<Prepared> prepared;
  try {
    // Prepared in the background while the previous sample was open, else loaded now.
    std::shared_ptr<gui::PreparedScene> p = prefetcher_->Take(*store_, name.toStdString());
    if (!p) {
      p = std::make_shared<gui::PreparedScene>();
      p->scene = gui::LoadSampleScene(*store_, name.toStdString(), ObjectStages());
      p->extras = Prepare(p->scene, options_, decimation_cache_);
    }
    scene_ = std::move(p->scene);
    prepared = std::any_cast<std::shared_ptr<Prepared>>(p->extras);
  } catch (const std::exception& e) {
    scene_.reset();
    shown_.clear();
    Status(tr("cannot load %1: %2").arg(name, e.what()));
    prefetcher_->Want(queue_->Neighbours(name));
    return;
  }
  flipped_.reset();
  const gui::SampleScene& sc = *scene_;
  // A new sample: every picture shows its whole photo again (the mask canvas fits by itself).
  for (gui::ImageView* v : {human_view_, six_views_, object_crop_, object_mask_crop_, contact_photo_}) v->FitView();
  for (store::ResultKind kind : kCheckedKinds) seen_[kind] = gui::SeenId(*store_, sc.sample.name, kind);
  human_shaded_ = prepared->human_shaded;
  human_silhouette_ = prepared->human_silhouette;
  UpdateHumanView();
  // A big object shows first from its decimated copy; the full mesh replaces it as soon as
  // the event loop is free (keys already queued, e.g. the next PageDown, go first).
  UpdateObjectViews(prepared->object_preview.NumVertices() > 0 ? &prepared->object_preview : nullptr);
  if (prepared->object_preview.NumVertices() > 0) full_views_timer_.start();
  LoadMaskEditor(name, /*restore_draft=*/true);
  LoadContacts();
  contact_photo_->SetImage(sc.photo);
  LoadTemplates();
  UpdateDecisionLabels();
  shown_ = name;
  Status(tr("opened %1 (lease for %2)").arg(name, Q(options_.annotator)));
  prefetcher_->Want(queue_->Neighbours(name));
}

// The mask editor shows the sample's current object mask on its whole canvas (an edited
// version keeps what was painted beyond the photo), with this annotator's crash draft on top
// when one exists.
void FilterWindow::LoadMaskEditor(const QString& name, bool restore_draft) {
  const gui::SampleScene& sc = *scene_;
  mask_canvas_->SetPhotoAndCanvas(sc.photo, sc.object_canvas, options_.mask_margin);
  QString mask_text = sc.object_mask_version > 0 ? tr("editing mask version %1").arg(sc.object_mask_version)
                                                 : tr("editing the imported mask");
  const fs::path draft = DraftPath(name);
  if (restore_draft && fs::exists(draft)) {
    try {
      const cv::Mat d = image::ReadMask(draft);
      if (d.size() == mask_canvas_->model().padded().size()) {
        mask_canvas_->RestorePadded(d);
        mask_text += tr(" · restored the unsaved draft");
      } else {
        mask_text += tr(" · draft %1 ignored: %2x%3, the canvas is %4x%5")
                         .arg(Q(draft.string()))
                         .arg(d.cols)
                         .arg(d.rows)
                         .arg(mask_canvas_->model().padded().cols)
                         .arg(mask_canvas_->model().padded().rows);
      }
    } catch (const std::exception& e) {
      mask_text += tr(" · draft unreadable: %1").arg(e.what());
    }
  }
  mask_label_->setText(mask_text);
}

void FilterWindow::UpdateHumanView() {
  if (!scene_) return;
  if (human_shaded_.empty() || !human_toggle_->isChecked()) {
    human_view_->SetImage(scene_->photo);
    return;
  }
  const double a = human_opacity_->value() / 100.0;
  cv::Mat blended;
  cv::addWeighted(human_shaded_, a, scene_->photo, 1.0 - a, 0.0, blended);
  cv::Mat out = scene_->photo.clone();
  blended.copyTo(out, human_silhouette_);
  human_view_->SetImage(out);
}

void FilterWindow::UpdateObjectViews(const mesh::TriangleMesh* preview) {
  const gui::SampleScene& sc = *scene_;
  if (!preview) full_views_timer_.stop();
  const mesh::TriangleMesh object = flipped_
                                        ? flipped_->canonical.Transformed(sc.world_from_body * flipped_->ObjectPose())
                                    : preview ? preview->Transformed(sc.world_from_body * sc.ObjectPose())
                                              : sc.ObjectInWorld(sc.ObjectPose());
  const std::vector<cv::Mat> views = render::RenderSixViews(*renderer_, object, options_.six_view_size);
  six_views_->SetImage(render::TileImages(views, 3));
  UpdateMeshVersionLabel();
  UpdateObjectCrops();
}

int FilterWindow::shown_mesh_version() const {
  if (!scene_) return 0;
  return flipped_ ? flipped_->version : scene_->mesh_version;
}

void FilterWindow::UpdateMeshVersionLabel() {
  const gui::SampleScene& sc = *scene_;
  const int shown = shown_mesh_version();
  QString origin;
  for (const auto& v : store_->ObjectMeshVersions(sc.sample.name)) {
    if (v.version != shown) continue;
    origin = v.author.annotator.empty() && v.author.run_id.empty()
                 ? tr("%1 at %2").arg(Q(v.source), Q(v.created_at))
                 : tr("%1 by %2 at %3").arg(Q(v.source), Q(v.author.ToString()), Q(v.created_at));
  }
  const std::string& stage = flipped_ ? flipped_->pose_stage : sc.pose_stage;
  QString text = tr("object mesh version %1 of %2 · %3 · pose: %4")
                     .arg(shown)
                     .arg(sc.latest_mesh_version)
                     .arg(origin, stage.empty() ? tr("none (canonical frame)") : Q(stage));
  if (flipped_)
    text = tr("PREVIOUS VERSION — ") + text;
  else if (sc.latest_mesh_version >= 2)
    text += tr(" · new reconstruction (V: show version %1)").arg(shown - 1);
  mesh_version_label_->setText(text);
  flip_button_->setEnabled(sc.latest_mesh_version >= 2);
}

void FilterWindow::FlipMeshVersion() {
  if (!scene_) return;
  const gui::SampleScene& sc = *scene_;
  if (flipped_) {
    flipped_.reset();
  } else if (sc.mesh_version >= 2) {
    try {
      flipped_ = gui::LoadObjectVersion(*store_, sc.sample.name, sc.mesh_version - 1, ObjectStages());
    } catch (const std::exception& e) {
      Status(tr("cannot load object mesh version %1: %2").arg(sc.mesh_version - 1).arg(e.what()));
      return;
    }
  } else {
    Status(tr("%1 has one object mesh version: nothing to flip to").arg(Q(sc.sample.name)));
    return;
  }
  UpdateObjectViews();
  Status(tr("showing object mesh version %1 of %2").arg(shown_mesh_version()).arg(sc.latest_mesh_version));
}

void FilterWindow::UpdateObjectCrops() {
  const gui::SampleScene& sc = *scene_;
  const cv::Rect crop = gui::CropRect(sc.object_mask, sc.assets.object_box, 0.15);
  object_crop_->SetImage(sc.photo(crop).clone());
  object_mask_crop_->SetImage(sc.object_mask(crop).clone());
}

void FilterWindow::UpdateDecisionLabels() {
  if (!scene_) return;
  const std::string n = scene_->sample.name;
  // The current decision, then the history: every decision made, the revoked ones (an undo, a
  // new reconstruction) struck through with who revoked them and when (newest first, at most 5).
  auto text = [&](DecisionTarget t) {
    const auto d = store_->LatestDecision(n, t);
    QString out =
        d ? tr("%1 by %2 at %3").arg(Q(store::ToString(d->decision)), Q(d->annotator), Q(d->created_at)).toHtmlEscaped()
          : tr("not decided");
    const std::vector<store::DecisionRecord> history = store_->DecisionHistory(n, t, /*with_revoked=*/true);
    constexpr int kShown = 5;
    int shown = 0;
    for (auto it = history.rbegin(); it != history.rend() && shown < kShown; ++it, ++shown) {
      QString line = tr("%1 by %2 at %3").arg(Q(store::ToString(it->decision)), Q(it->annotator), Q(it->created_at));
      if (!it->revoked_at.empty()) {
        line = tr("<s>%1</s> revoked by %2 at %3")
                   .arg(line.toHtmlEscaped(), Q(it->revoked_by).toHtmlEscaped(), Q(it->revoked_at));
        if (!it->revoke_reason.empty()) line += tr(" (%1)").arg(Q(it->revoke_reason).toHtmlEscaped());
      } else {
        line = line.toHtmlEscaped();
      }
      out += QStringLiteral("<br>&nbsp;&nbsp;") + line;
    }
    if (history.size() > kShown) out += tr("<br>&nbsp;&nbsp;(%1 earlier)").arg(history.size() - kShown);
    return out;
  };
  human_decision_->setText(tr("<b>human</b>: %1").arg(text(DecisionTarget::kHuman)));
  object_decision_->setText(tr("<b>object</b>: %1").arg(text(DecisionTarget::kObject)));
}

void FilterWindow::Status(const QString& text) {
  last_status_ = text;
  statusBar()->showMessage(text);
}

void FilterWindow::Decide(DecisionTarget target, Decision decision) {
  if (!scene_) return;
  const std::string n = scene_->sample.name;
  std::int64_t decision_id = 0;
  bool was_done = false;
  try {
    if (!queue_->RenewLease()) {
      Status(tr("not saved: the lease on %1 is lost").arg(Q(n)));
      return;
    }
    const store::ResultKind kind =
        target == DecisionTarget::kHuman ? store::ResultKind::kHumanDecision : store::ResultKind::kObjectDecision;
    was_done = queue_->state(queue_->current()).done;
    const auto id = CheckedWrite(kind, [&] { return store_->SetDecision(n, target, decision, options_.annotator); });
    if (!id) return;
    decision_id = *id;
  } catch (const std::exception& e) {
    Status(tr("not saved: %1").arg(e.what()));
    return;
  }
  UndoEntry u{UndoEntry::kDecision, n};
  u.target = target;
  u.decision_id = decision_id;
  undo_.push_back(u);
  const auto d = store_->LatestDecision(n, target);
  Status(tr("saved %1 %2: %3 (%4, %5)")
             .arg(Q(n), Q(store::ToString(target)), Q(store::ToString(decision)), Q(options_.annotator),
                  d ? Q(d->created_at) : QString()));
  UpdateDecisionLabels();
  queue_->RefreshCurrent();
  AdvanceWhenDone(was_done);
}

void FilterWindow::AdvanceWhenDone(bool was_done) {
  if (options_.review || was_done || !queue_->state(queue_->current()).done) return;
  const QString finished = queue_->current();
  const QString status = last_status_;
  if (!queue_->NextUnfinished()) {
    Status(tr("%1 · %2 has every step done; no other sample is left to do").arg(status, finished));
    return;
  }
  ShowScreen(kHuman);
  Status(tr("%1 · %2 has every step done: on to %3").arg(status, finished, queue_->current()));
}

std::optional<std::int64_t> FilterWindow::CheckedWrite(store::ResultKind kind,
                                                       const std::function<std::int64_t()>& write) {
  const std::string n = scene_->sample.name;
  if (options_.review) {
    Status(tr("review mode: nothing is changed; approve (Y) or reject (Ctrl+1…4, Ctrl+E)"));
    return std::nullopt;
  }
  const std::int64_t seen = seen_.count(kind) ? seen_.at(kind) : 0;
  const auto id = gui::WriteWithConfirmation(this, *store_, n, kind, options_.annotator, seen, write);
  if (!id) {
    Status(tr("not saved: the other annotator's %1 of %2 stays").arg(Q(store::ToString(kind)), Q(n)));
    queue_->RefreshCurrent();
    return std::nullopt;
  }
  seen_[kind] = *id;
  review_->Refresh();  // a rejected result changed awaits review again
  return id;
}

void FilterWindow::Pass() {
  Decide(tabs_->currentIndex() == kHuman ? DecisionTarget::kHuman : DecisionTarget::kObject, Decision::kPass);
}

void FilterWindow::Delete() {
  Decide(tabs_->currentIndex() == kHuman ? DecisionTarget::kHuman : DecisionTarget::kObject, Decision::kDelete);
}

void FilterWindow::NeedsReconstruction() { Decide(DecisionTarget::kObject, Decision::kNeedsReconstruction); }

void FilterWindow::UndoLastDecision() {
  if (undo_.empty()) {
    Status(tr("nothing to undo"));
    return;
  }
  const UndoEntry u = undo_.back();
  // An undo right after the window moved on (AdvanceWhenDone) goes back to the sample it undoes.
  if (Q(u.sample) != queue_->current() && !queue_->Open(Q(u.sample))) {
    Status(tr("cannot undo on %1: it cannot be opened (another annotator holds it)").arg(Q(u.sample)));
    return;
  }
  undo_.pop_back();
  try {
    switch (u.kind) {
      case UndoEntry::kDecision: {
        // Only the decision this window made: another annotator's later one stays.
        const auto latest = store_->LatestDecision(u.sample, u.target);
        if (!latest || latest->id != u.decision_id) {
          Status(tr("cannot undo the %1 %2 decision: it is no longer the current one")
                     .arg(Q(u.sample), Q(store::ToString(u.target))));
          break;
        }
        if (!store_->RevokeLastDecision(u.sample, u.target, options_.annotator, u.decision_id)) {
          Status(tr("cannot undo the %1 %2 decision: another change came first")
                     .arg(Q(u.sample), Q(store::ToString(u.target))));
          break;
        }
        const auto now = store_->LatestDecision(u.sample, u.target);
        Status(tr("undone: %1 %2 decision %3 (now %4)")
                   .arg(Q(u.sample), Q(store::ToString(u.target)), Q(store::ToString(latest->decision)),
                        now ? Q(store::ToString(now->decision)) : tr("undecided")));
        break;
      }
      case UndoEntry::kContacts:
        store_->SetContactParts(u.sample, u.previous_parts, u.part_map_version,
                                store::Author::Annotator(options_.annotator));
        if (scene_ && scene_->sample.name == u.sample) picker_->SetSelected(u.previous_parts);
        Status(tr("undone: %1 contacts (back to %2 parts)").arg(Q(u.sample)).arg(u.previous_parts.size()));
        break;
      case UndoEntry::kTemplate: {
        // Only the assignment this window made: another annotator's later one stays.
        const auto latest = store_->LatestTemplate(u.sample);
        if (!latest || latest->id != u.template_id) {
          Status(tr("cannot undo the template %1 of %2: it is no longer the current assignment")
                     .arg(Q(u.template_path), Q(u.sample)));
          break;
        }
        if (!store_->RevokeLastTemplate(u.sample, options_.annotator, u.template_id)) {
          Status(
              tr("cannot undo the template %1 of %2: another change came first").arg(Q(u.template_path), Q(u.sample)));
          break;
        }
        const auto now = store_->LatestTemplate(u.sample);
        if (scene_ && scene_->sample.name == u.sample) {
          template_label_->setText(now ? tr("assigned: %1 (%2)").arg(Q(now->template_path), Q(now->annotator))
                                       : tr("no template assigned"));
        }
        Status(tr("undone: %1 template %2 (now %3)")
                   .arg(Q(u.sample), Q(u.template_path), now ? Q(now->template_path) : tr("none")));
        break;
      }
      case UndoEntry::kMask: {
        const auto latest = store_->LatestMask(u.sample, "object");
        if (!latest || latest->version != u.mask_version) {
          Status(tr("cannot undo object mask version %1 of %2: it is no longer the current version")
                     .arg(u.mask_version)
                     .arg(Q(u.sample)));
          break;
        }
        if (!store_->RevokeLastMaskVersion(u.sample, "object", options_.annotator, u.mask_version)) {
          Status(tr("cannot undo object mask version %1 of %2: another change came first")
                     .arg(u.mask_version)
                     .arg(Q(u.sample)));
          break;
        }
        const auto now = store_->LatestMask(u.sample, "object");
        if (scene_ && scene_->sample.name == u.sample) {
          // The editor and the object check show the mask that is current again.
          scene_->object_canvas = store::LoadCurrentMaskCanvas(*store_, u.sample, scene_->assets, "object");
          scene_->object_mask = store::LoadCurrentMask(*store_, u.sample, scene_->assets, "object");
          if (scene_->object_mask.empty()) scene_->object_mask = cv::Mat::zeros(scene_->photo.size(), CV_8UC1);
          scene_->object_mask_version = scene_->object_canvas.version;
          std::error_code ec;
          fs::remove(DraftPath(Q(u.sample)), ec);
          LoadMaskEditor(Q(u.sample), /*restore_draft=*/false);
          UpdateObjectCrops();
        }
        Status(tr("undone: %1 object mask version %2 (now %3)")
                   .arg(Q(u.sample))
                   .arg(u.mask_version)
                   .arg(now ? tr("version %1").arg(now->version) : tr("the imported mask")));
        break;
      }
    }
  } catch (const std::exception& e) {
    Status(tr("undo failed: %1").arg(e.what()));
  }
  UpdateDecisionLabels();
  queue_->RefreshCurrent();
}

void FilterWindow::OnStroke() {
  if (!scene_) return;
  // The draft keeps the whole canvas (also outside the photo) so a crash loses at most the
  // stroke in progress.
  const fs::path draft = DraftPath(queue_->current());
  try {
    fs::create_directories(draft.parent_path());
    image::WriteImage(draft, mask_canvas_->model().padded());
    Status(tr("mask draft saved (%1 pixels in the photo); Ctrl+S saves a version")
               .arg(cv::countNonZero(mask_canvas_->model().MaskInImage())));
  } catch (const std::exception& e) {
    Status(tr("draft not saved: %1").arg(e.what()));
  }
}

void FilterWindow::SaveMask() {
  if (!scene_) return;
  const std::string n = scene_->sample.name;
  try {
    if (!queue_->RenewLease()) {
      Status(tr("mask not saved: the lease on %1 is lost").arg(Q(n)));
      return;
    }
    // The whole canvas, also what lies beyond the photo's border, with its offset.
    const store::MaskCanvas canvas = mask_canvas_->model().Canvas();
    const bool was_done = queue_->state(queue_->current()).done;
    int v = 0;
    const auto written = CheckedWrite(store::ResultKind::kObjectMask, [&]() -> std::int64_t {
      v = store_->AddMaskVersion(n, "object", gui::EncodeMaskPng(canvas.mask), options_.annotator, canvas.offset_x,
                                 canvas.offset_y);
      return store_->LatestMask(n, "object")->id;  // the record's id (seen_); v is its version
    });
    if (!written) return;
    UndoEntry u{UndoEntry::kMask, n};
    u.mask_version = v;
    undo_.push_back(u);
    scene_->object_canvas = canvas;
    scene_->object_canvas.version = v;
    scene_->object_mask = mask_canvas_->model().MaskInImage();
    scene_->object_mask_version = v;
    UpdateObjectCrops();
    std::error_code ec;
    fs::remove(DraftPath(queue_->current()), ec);
    mask_label_->setText(tr("saved as mask version %1").arg(v));
    Status(tr("saved %1 object mask version %2 (%3x%4 canvas at %5, %6; %7)")
               .arg(Q(n))
               .arg(v)
               .arg(canvas.mask.cols)
               .arg(canvas.mask.rows)
               .arg(canvas.offset_x)
               .arg(canvas.offset_y)
               .arg(Q(options_.annotator)));
    queue_->RefreshCurrent();
    AdvanceWhenDone(was_done);
  } catch (const std::exception& e) {
    // The painted mask stays in the editor and in its draft (written with every stroke).
    Status(tr("mask not saved (the painted mask is kept in its draft; save again once the store answers): %1")
               .arg(e.what()));
  }
}

void FilterWindow::SetMaskAssistMarking(bool on) {
  mask_canvas_->SetSeedMode(on);
  if (on) ShowScreen(kMask);
  Status(on ? tr("mask assist: mark the object with the left button, background with the right; Ctrl+R runs")
            : tr("mask assist marks off: strokes paint the mask again"));
}

bool FilterWindow::RunMaskAssist() {
  if (!scene_) return false;
  ShowScreen(kMask);
  if (assist_running_) {
    Status(tr("the mask assist is running (%1 / %2 GrabCut iterations); Esc on the mask cancels it")
               .arg(assist_timings_.iterations)
               .arg(assist_timings_.total));
    return false;
  }
  cv::Rect box;
  if (const auto& b = scene_->assets.object_box) {
    box = cv::Rect(cv::Point(static_cast<int>(std::floor((*b)[0])), static_cast<int>(std::floor((*b)[1]))),
                   cv::Point(static_cast<int>(std::ceil((*b)[2])) + 1, static_cast<int>(std::ceil((*b)[3])) + 1));
  }
  auto input = std::make_shared<gui::MaskCanvas::AssistInput>();
  std::string error;
  if (!mask_canvas_->AssistInputFor(box, input.get(), &error)) {
    Status(tr("mask assist failed: %1").arg(Q(error)));
    return false;
  }
  // A cancelled run still finishing its iteration: wait for it (at most one iteration).
  if (assist_thread_.joinable()) assist_thread_.join();
  mask_canvas_->DiscardAssist();
  assist_cancel_ = CancelToken();
  const int generation = ++assist_generation_;
  assist_thread_generation_ = generation;
  assist_running_ = true;
  assist_sample_ = scene_->sample.name;
  assist_revision_ = input->revision;
  const image::MaskAssistOptions assist_options;
  assist_timings_ = AssistTimings{};
  assist_timings_.total = assist_options.iterations;
  assist_clock_.start();
  assist_thread_ = std::thread([this, input, assist_options, cancel = assist_cancel_, generation, hook = assist_hook_] {
    cv::Mat result;
    QString failure;
    try {
      result = image::AssistMask(
          input->photo, input->mask, input->box, input->seeds, assist_options,
          [this, generation, &hook](std::size_t done, std::size_t total, const std::string&) {
            if (hook) hook(static_cast<int>(done), static_cast<int>(total));
            QMetaObject::invokeMethod(
                this, [this, generation, done, total] { OnMaskAssistProgress(generation, int(done), int(total)); },
                Qt::QueuedConnection);
          },
          cancel);
    } catch (const std::exception& e) {
      failure = QString::fromUtf8(e.what());
    }
    QMetaObject::invokeMethod(
        this, [this, generation, result, failure] { OnMaskAssistFinished(generation, result, failure); },
        Qt::QueuedConnection);
  });
  UpdateMaskAssistUi();
  Status(tr("mask assist running on %1 (%2 GrabCut iterations; Esc on the mask cancels)…")
             .arg(Q(assist_sample_))
             .arg(assist_timings_.total));
  return true;
}

void FilterWindow::CancelMaskAssist() {
  if (!assist_running_) return;
  assist_cancel_.Cancel();
  ++assist_generation_;  // whatever the run still posts is dropped
  assist_running_ = false;
  UpdateMaskAssistUi();
  Status(tr("mask assist on %1 cancelled; the mask is unchanged").arg(Q(assist_sample_)));
}

void FilterWindow::OnMaskAssistProgress(int generation, int done, int total) {
  if (generation != assist_generation_ || !assist_running_) return;
  if (assist_timings_.first_progress_ms < 0) assist_timings_.first_progress_ms = assist_clock_.nsecsElapsed() / 1e6;
  assist_timings_.iterations = std::max(assist_timings_.iterations, done);
  assist_timings_.total = total;
  assist_progress_->setRange(0, total);
  assist_progress_->setValue(assist_timings_.iterations);
}

void FilterWindow::OnMaskAssistFinished(int generation, const cv::Mat& result, const QString& error) {
  // The run of assist_thread_ has posted its last event (an older one was joined before a
  // newer one started).
  if (generation == assist_thread_generation_ && assist_thread_.joinable()) assist_thread_.join();
  if (generation != assist_generation_ || !assist_running_) {
    // Cancelled: by Esc, or by opening another sample; its result belongs to no one on screen.
    if (!result.empty()) {
      Status(tr("mask assist result for %1 dropped (cancelled%2)")
                 .arg(Q(assist_sample_), shown_ != Q(assist_sample_) ? tr(": %1 is open now").arg(shown_) : QString()));
    }
    return;
  }
  assist_running_ = false;
  assist_timings_.result_ms = assist_clock_.nsecsElapsed() / 1e6;
  UpdateMaskAssistUi();
  if (!error.isEmpty()) {
    Status(tr("mask assist failed: %1").arg(error));
    return;
  }
  if (!scene_ || scene_->sample.name != assist_sample_) {
    Status(tr("mask assist result for %1 dropped: %2 is open now").arg(Q(assist_sample_), shown_));
    return;
  }
  const cv::Mat before = mask_canvas_->model().MaskInImage();
  if (!mask_canvas_->ShowAssistResult(result, assist_revision_)) {
    Status(tr("mask assist result dropped: the mask or the marks changed while it ran (Ctrl+R runs it again)"));
    return;
  }
  Status(tr("mask assist preview (cyan): %1 px in the photo, was %2; IoU with the current mask %3; %4 ms · "
            "Ctrl+Return accepts, Esc discards")
             .arg(cv::countNonZero(result))
             .arg(cv::countNonZero(before))
             .arg(image::MaskIoU(before, result), 0, 'f', 3)
             .arg(assist_timings_.result_ms, 0, 'f', 0));
}

void FilterWindow::UpdateMaskAssistUi() {
  assist_run_button_->setText(assist_running_ ? tr("Cancel assist (Esc)") : tr("Run assist (Ctrl+R)"));
  assist_progress_->setRange(0, std::max(1, assist_timings_.total));
  assist_progress_->setValue(0);
  assist_progress_->setFormat(assist_running_ ? tr("GrabCut %v / %m") : tr("GrabCut"));
}

void FilterWindow::AcceptMaskAssist() {
  if (assist_running_) {
    Status(tr("the mask assist is still running: its preview comes first (Esc on the mask cancels it)"));
    return;
  }
  if (!mask_canvas_->AcceptAssist()) {
    Status(tr("no mask assist preview to accept (Ctrl+R runs the assist)"));
    return;
  }
  // The strokeFinished signal wrote the draft; the status says what to do next.
  Status(tr("mask assist accepted (Ctrl+Z undoes it); Ctrl+S saves a mask version"));
}

void FilterWindow::DiscardMaskAssist() {
  if (!mask_canvas_->has_preview()) return;
  mask_canvas_->DiscardAssist();
  Status(tr("mask assist preview discarded; the mask is unchanged"));
}

void FilterWindow::LoadTemplates() {
  templates_->clear();
  if (!scene_) return;
  const auto current = store_->LatestTemplate(scene_->sample.name);
  template_label_->setText(current ? tr("assigned: %1 (%2)").arg(Q(current->template_path), Q(current->annotator))
                                   : tr("no template assigned"));
  if (options_.templates.empty()) {
    template_label_->setText(template_label_->text() + tr(" · no template library (--templates DIR)"));
    return;
  }
  const fs::path dir = options_.templates / scene_->sample.category;
  if (!fs::is_directory(dir)) {
    template_label_->setText(template_label_->text() + tr(" · no folder %1").arg(Q(dir.string())));
    return;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".ply" || ext == ".obj" || ext == ".PLY" || ext == ".OBJ"))
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  render::OffscreenRenderer thumbs;
  thumbs.SetBackground({60, 60, 60});
  for (const fs::path& f : files) {
    QIcon icon;
    try {
      const mesh::TriangleMesh m = mesh::ReadMesh(f);
      thumbs.Clear();
      thumbs.AddMesh(m, {190, 190, 200});
      // A three-quarter view from the front, above.
      const camera::Bounds b = camera::MeshBounds({&m});
      const Eigen::Vector3d eye = b.center + 3.2 * b.radius * Eigen::Vector3d(0.6, -0.5, -0.8).normalized();
      const cv::Mat img = thumbs.Render(camera::LookAtCamera(eye, b.center, {0, -1, 0}, 128, 128, 30));
      icon = QIcon(QPixmap::fromImage(gui::ToQImage(img)));
    } catch (const std::exception& e) {
      Status(tr("template %1 unreadable: %2").arg(Q(f.string()), e.what()));
      continue;
    }
    auto* item = new QListWidgetItem(icon, Q(f.filename().string()), templates_);
    item->setData(Qt::UserRole, Q(f.string()));
  }
}

void FilterWindow::AssignSelectedTemplate() {
  if (!scene_) return;
  QListWidgetItem* item = templates_->currentItem();
  if (!item) {
    Status(tr("select a template first"));
    return;
  }
  const std::string n = scene_->sample.name;
  if (options_.review) {
    Status(tr("review mode: nothing is changed; approve (Y) or reject (Ctrl+1…4, Ctrl+E)"));
    return;
  }
  fs::path path = item->data(Qt::UserRole).toString().toStdString();
  const std::string root = store_->dataset_root();
  std::string stored = path.string();
  if (!root.empty()) {
    const fs::path rel = fs::relative(path, root);
    if (!rel.empty() && rel.native().rfind("..", 0) != 0) stored = rel.generic_string();
  }
  try {
    UndoEntry u{UndoEntry::kTemplate, n};
    u.template_id = store_->AssignTemplate(n, stored, options_.annotator);
    u.template_path = stored;
    undo_.push_back(u);
    template_label_->setText(tr("assigned: %1 (%2)").arg(Q(stored), Q(options_.annotator)));
    Status(tr("saved %1 template %2 for re-reconstruction (%3)").arg(Q(n), Q(stored), Q(options_.annotator)));
  } catch (const std::exception& e) {
    Status(tr("template not saved: %1").arg(e.what()));
  }
}

// The picker always shows the sample on screen: its body and stored parts, or, where no part
// map fits its body, nothing (never the previous sample's).
void FilterWindow::LoadContacts() {
  const gui::SampleScene& sc = *scene_;
  QString why;
  contact_map_ = part_maps_.For(static_cast<int>(sc.human.NumVertices()), &why);
  confirm_contacts_->setEnabled(contact_map_ != nullptr);
  if (!contact_map_) {
    picker_->Clear();
    picker_->setEnabled(false);
    contact_label_->setText(why);
    return;
  }
  picker_->setEnabled(true);
  picker_->SetBody(sc.human, contact_map_->part_of_vertex);
  const auto c = store_->LatestContactParts(sc.sample.name);
  picker_->SetSelected(c ? c->part_ids : std::vector<int>{});
  QString text = c ? tr("contacts saved by %1 at %2 (part map %3)")
                         .arg(Q(c->author.ToString()), Q(c->created_at), Q(c->part_map_version))
                   : tr("no contacts yet: click the parts that touch the object (on the body or in the list); "
                        "Return confirms them (none ticked: no contact)");
  if (part_maps_.IsModelMap(contact_map_)) text += QStringLiteral(" · ") + part_maps_.model_note();
  contact_label_->setText(text);
}

void FilterWindow::OnContactsChanged(const std::vector<int>& parts) {
  if (!scene_ || !contact_map_) return;
  const std::string n = scene_->sample.name;
  try {
    const auto previous = store_->LatestContactParts(n);
    const auto written = CheckedWrite(store::ResultKind::kContacts, [&] {
      return store_->SetContactParts(n, parts, contact_map_->version, store::Author::Annotator(options_.annotator));
    });
    if (!written) {
      // Declined (or review mode): the picker shows the stored parts again.
      if (auto c = store_->LatestContactParts(n)) picker_->SetSelected(c->part_ids);
      return;
    }
    UndoEntry u{UndoEntry::kContacts, n};
    u.had_contacts = previous.has_value();
    if (previous) u.previous_parts = previous->part_ids;
    u.part_map_version = previous ? previous->part_map_version : contact_map_->version;
    undo_.push_back(u);
    QStringList names;
    for (int p : parts) names << Q(body::PartNames()[p]);
    contact_label_->setText(tr("contacts: %1").arg(names.isEmpty() ? tr("none") : names.join(", ")));
    Status(tr("saved %1 contacts: %2 parts (part map %3, %4)")
               .arg(Q(n))
               .arg(parts.size())
               .arg(Q(contact_map_->version), Q(options_.annotator)));
    // Parts are picked one click at a time, so a contact write never moves on by itself:
    // Return (ConfirmContacts) does.
    queue_->RefreshCurrent();
    Status(last_status_ + tr(" · Return confirms the set and goes on"));
  } catch (const std::exception& e) {
    Status(tr("contacts not saved: %1").arg(e.what()));
  }
}

bool FilterWindow::ConfirmContacts() {
  if (!scene_) return false;
  ShowScreen(kContacts);
  if (options_.review) {
    Status(tr("review mode: nothing is changed; approve (Y) or reject (Ctrl+1…4, Ctrl+E)"));
    return false;
  }
  if (!contact_map_) {
    Status(tr("contacts not saved: %1").arg(contact_label_->text()));
    return false;
  }
  const std::string n = scene_->sample.name;
  std::vector<int> parts = picker_->Selected();
  std::sort(parts.begin(), parts.end());
  try {
    const auto stored = store_->LatestAnnotatedContactParts(n);
    std::vector<int> stored_parts = stored ? stored->part_ids : std::vector<int>{};
    std::sort(stored_parts.begin(), stored_parts.end());
    const bool mine = stored && stored->author.annotator == options_.annotator && stored->author.run_id.empty() &&
                      stored_parts == parts && stored->part_map_version == contact_map_->version;
    if (!mine) {
      OnContactsChanged(parts);
      const auto now = store_->LatestAnnotatedContactParts(n);
      if (!now || now->author.annotator != options_.annotator) return false;  // not saved (said why)
    }
  } catch (const std::exception& e) {
    Status(tr("contacts not saved: %1").arg(e.what()));
    return false;
  }
  const QString saved = parts.empty() ? tr("no contact") : tr("%1 contact parts").arg(parts.size());
  queue_->RefreshCurrent();
  if (queue_->state(queue_->current()).done) {
    Status(tr("%1 confirmed for %2").arg(saved, Q(n)));
    AdvanceWhenDone(/*was_done=*/false);
    return true;
  }
  // The first step of this sample still to do.
  const auto h = store_->LatestDecision(n, DecisionTarget::kHuman);
  const auto o = store_->LatestDecision(n, DecisionTarget::kObject);
  if (!h) {
    ShowScreen(kHuman);
    Status(tr("%1 confirmed for %2; the human is not decided yet (P passes, Del deletes)").arg(saved, Q(n)));
  } else if (!o) {
    ShowScreen(kObject);
    Status(tr("%1 confirmed for %2; the object is not decided yet (P, Del or R)").arg(saved, Q(n)));
  } else {
    ShowScreen(kMask);
    Status(
        tr("%1 confirmed for %2; the object mask is not saved yet (Ctrl+S saves it, also unchanged)").arg(saved, Q(n)));
  }
  return true;
}

}  // namespace hoi::filter
