// QtTest tests of working as a team: two windows of the real apps with different annotators
// on one store (no silent overwrite, fresh queues, single-click rows, the current sample's
// line), and review (reject → back in the annotator's queue with the reason).
// Run under xvfb-run (see CMakeLists.txt).
#include "hoi/store/team.h"

#include <QAbstractButton>
#include <QApplication>
#include <QElapsedTimer>
#include <QListWidget>
#include <QMessageBox>
#include <QSettings>
#include <QStandardPaths>
#include <QToolBar>
#include <QtTest/QtTest>
#include <filesystem>
#include <fstream>

#include "align_window.h"
#include "filter_test_util.h"
#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/gui/review_panel.h"
#include "hoi/store/dataset_io.h"

using hoi::gui_test::RowText;

namespace fs = std::filesystem;
using hoi::gui_test::Present;
using hoi::gui_test::ShowAndWait;
using hoi::gui_test::TestRoot;
using hoi::store::Decision;
using hoi::store::DecisionTarget;

namespace {

hoi::gui_test::GuiFixture PassedFixture(const char* name) {
  auto fx = hoi::gui_test::MakeGuiFixture(TestRoot(name));
  auto st = hoi::store::AnnotationStore::Open(fx.store);
  for (const std::string& s : fx.samples) {
    st.SetDecision(s, DecisionTarget::kHuman, Decision::kPass, "filterer");
    st.SetDecision(s, DecisionTarget::kObject, Decision::kPass, "filterer");
  }
  return fx;
}

hoi::align::AlignOptions AlignOpts(const hoi::gui_test::GuiFixture& fx, const std::string& annotator) {
  hoi::align::AlignOptions o;
  o.store = fx.store;
  o.annotator = annotator;
  o.part_map = fx.part_map;
  o.novel_view_size = 160;
  return o;
}

// Answers the next "replace another annotator's result?" question (Yes or No) and records
// its text in *text.
void AnswerOverwriteQuestion(bool yes, QString* text) {
  hoi::gui_test::AnswerNextQuestion("confirm_overwrite", yes, text);
}

// Clicks once on the row of `name` in a queue's list; false when it is not listed.
bool ClickRow(hoi::gui::SampleQueue* queue, const QString& name) {
  QListWidget* list = queue->list();
  for (int r = 0; r < list->count(); ++r) {
    QListWidgetItem* item = list->item(r);
    if (item->data(Qt::UserRole).toString() != name) continue;
    list->scrollToItem(item);
    QTest::mouseClick(list->viewport(), Qt::LeftButton, {}, list->visualItemRect(item).center());
    return true;
  }
  return false;
}

}  // namespace

class TeamTest : public QObject {
  Q_OBJECT
 private:
  // hoi-align asks before saving a pose with a lower object IoU than it opened with; these
  // tests save such poses on the way (the question is tested in align_refine_test.cc): yes.
  hoi::gui_test::QuestionAnswerer lower_iou_{"confirm_lower_iou", true};

 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }

  // Two hoi-align windows, alice and bob, on one store. Bob cannot take the sample alice holds
  // (shown locked in his list); once she saved it and moved on, his list says so at once, his
  // "next unannotated" skips it, and a single click opens it. His save over her pose asks
  // first: No keeps hers, Yes keeps both in the history and is audited; her window's list
  // then says bob's.
  void alignSecondAnnotatorMustConfirmReplacingAPose() {
    const auto fx = PassedFixture("team_align");
    hoi::align::AlignWindow alice(AlignOpts(fx, "alice"));
    hoi::align::AlignWindow bob(AlignOpts(fx, "bob"));
    ShowAndWait(alice);
    QTRY_VERIFY_WITH_TIMEOUT(!alice.scoring_pending() && !bob.scoring_pending(), 60000);
    QVERIFY(alice.queue()->Open("box/s000"));
    bob.queue()->Reload();
    QVERIFY2(RowText(bob.queue(), "box/s000").contains("[held by alice]"),
             qPrintable(RowText(bob.queue(), "box/s000")));
    QVERIFY(!bob.queue()->Open("box/s000"));
    QVERIFY(bob.last_status().contains("alice"));

    alice.Step(hoi::align::AlignWindow::Op::kTranslate, 0, +1, true);
    alice.Save();
    QVERIFY2(alice.last_status().startsWith("saved"), qPrintable(alice.last_status()));
    QVERIFY(alice.queue()->current_label()->text().contains("box/s000"));
    QVERIFY(alice.queue()->current_label()->text().contains("fine by alice"));
    QVERIFY(alice.queue()->Open("box/s001"));  // moves on: the lease on s000 is released

    // Bob's window becomes active: its list is re-read.
    const int reloads = bob.queue()->reloads();
    ShowAndWait(bob);
    QTRY_VERIFY(bob.queue()->reloads() > reloads);
    QVERIFY2(RowText(bob.queue(), "box/s000").contains("fine by alice"), qPrintable(RowText(bob.queue(), "box/s000")));
    QVERIFY(bob.queue()->NextUnfinished());
    QVERIFY(bob.current_sample() != "box/s000");
    QVERIFY(bob.current_sample() != "box/s001");  // alice holds it

    QVERIFY(ClickRow(bob.queue(), "box/s000"));  // one click opens the row
    QTRY_COMPARE(bob.shown_sample(), QString("box/s000"));
    QVERIFY(bob.queue()->current_label()->text().contains("fine by alice"));
    auto st = hoi::store::AnnotationStore::Open(fx.store);
    const hoi::geometry::Sim3 alices = Present(st.LatestPose("box/s000", hoi::store::kStageFine)).object_from_canonical;
    bob.Step(hoi::align::AlignWindow::Op::kTranslate, 1, +1, true);

    QString question;
    AnswerOverwriteQuestion(false, &question);
    bob.Save();
    QVERIFY2(question.contains("alice"), qPrintable(question));
    QVERIFY2(bob.last_status().startsWith("not saved"), qPrintable(bob.last_status()));
    QCOMPARE(st.PoseHistory("box/s000", hoi::store::kStageFine).size(), size_t(1));

    AnswerOverwriteQuestion(true, &question);
    bob.Save();
    QVERIFY2(bob.last_status().startsWith("saved"), qPrintable(bob.last_status()));
    const auto history = st.PoseHistory("box/s000", hoi::store::kStageFine);
    QCOMPARE(history.size(), size_t(2));
    QCOMPARE(history[0].author.annotator, std::string("alice"));
    QCOMPARE(history[1].author.annotator, std::string("bob"));
    QVERIFY((history[0].object_from_canonical.translation - alices.translation).norm() < 1e-12);
    QVERIFY((history[1].object_from_canonical.translation - alices.translation).norm() > 1e-3);
    const auto log = st.AuditLog("box/s000");
    QCOMPARE(log.back().action, std::string("confirm_overwrite"));
    QCOMPARE(log.back().details["replaced_annotator"].get<std::string>(), std::string("alice"));
    // A second save of his own needs no question.
    bob.Step(hoi::align::AlignWindow::Op::kTranslate, 1, +1, false);
    bob.Save();
    QVERIFY2(bob.last_status().startsWith("saved"), qPrintable(bob.last_status()));

    ShowAndWait(alice);
    QTRY_VERIFY2(RowText(alice.queue(), "box/s000").contains("fine by bob"),
                 qPrintable(RowText(alice.queue(), "box/s000")));
  }

  // Two hoi-filter windows: a decision over another annotator's decision asks first; the
  // periodic refresh shows what the other window decided.
  void filterSecondAnnotatorMustConfirmReplacingADecision() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("team_filter"));
    hoi::filter::FilterWindow alice(hoi::gui_test::FilterOptionsFor(fx, "alice"));
    hoi::filter::FilterWindow bob(hoi::gui_test::FilterOptionsFor(fx, "bob"));
    bob.queue()->SetRefreshInterval(std::chrono::milliseconds(100));
    QVERIFY(alice.queue()->Open("box/s000"));
    alice.ShowScreen(hoi::filter::FilterWindow::kHuman);
    alice.Pass();
    alice.ShowScreen(hoi::filter::FilterWindow::kObject);
    alice.Pass();
    hoi::gui_test::SaveMaskAndContacts(fx.store, "box/s000", "alice");  // the sample's last steps
    QVERIFY(alice.queue()->Open("box/s001"));
    QTRY_VERIFY2(RowText(bob.queue(), "box/s000").startsWith("✔"), qPrintable(RowText(bob.queue(), "box/s000")));
    QVERIFY(RowText(bob.queue(), "box/s000").contains("by alice"));
    QVERIFY(RowText(bob.queue(), "box/s001").contains("[held by alice]"));
    QVERIFY(bob.queue()->NextUnfinished());
    QCOMPARE(bob.current_sample(), QString("box/s002"));

    QVERIFY(bob.queue()->Open("box/s000"));
    bob.ShowScreen(hoi::filter::FilterWindow::kHuman);
    QString question;
    AnswerOverwriteQuestion(true, &question);
    bob.Delete();
    QVERIFY2(question.contains("alice") && question.contains("human decision"), qPrintable(question));
    auto st = hoi::store::AnnotationStore::Open(fx.store);
    const auto history = st.DecisionHistory("box/s000", DecisionTarget::kHuman);
    QCOMPARE(history.size(), size_t(2));
    QCOMPARE(history[0].annotator, std::string("alice"));
    QCOMPARE(history[1].annotator, std::string("bob"));
    QCOMPARE(history[1].decision, Decision::kDelete);
    QCOMPARE(st.AuditLog("box/s000").back().action, std::string("confirm_overwrite"));
  }

  // Contacts that came in through an import (hoi-synth's, authored "hoi-synth") are no one's
  // work in this store: a click on a part replaces them without the "another annotator"
  // question; contacts another annotator saved here do ask.
  void filterImportedContactsAreNotAnotherAnnotatorsWork() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("team_imported_contacts"), 2);
    {
      // box/s100: a copy of box/s000 imported (a second import of the dataset: the others are
      // unchanged) with hoi-synth's contacts in its manifest entry.
      const fs::path dataset = fx.root / "dataset";
      fs::copy(dataset / "box" / "s000", dataset / "box" / "s100", fs::copy_options::recursive);
      std::ofstream(dataset / "manifest.json")
          << nlohmann::json{{"format", "hoikit-manifest/1"},
                            {"samples",
                             {{{"name", "box/s100"},
                               {"canonical_mesh", "obj_pcd_h_align.obj"},
                               {"contacts",
                                {{{"parts", {hoi::body::PartId("torso")}},
                                  {"part_map_version", "hoikit-partmap/1:gui-test-humanoid"},
                                  {"author", {{"annotator", "hoi-synth"}}}}}}}}}}
                 .dump();
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      QCOMPARE(hoi::store::ImportDataset(st, dataset).imported, 1);
      QCOMPARE(Present(st.LatestAnnotatedContactParts("box/s100")).author.annotator, std::string("hoi-synth"));
      st.SetContactParts("box/s001", {hoi::body::PartId("head")}, "hoikit-partmap/1:gui-test-humanoid",
                         hoi::store::Author::Annotator("bob"));
    }
    hoi::filter::FilterWindow w(hoi::gui_test::FilterOptionsFor(fx, "alice"));
    ShowAndWait(w);
    hoi::gui_test::QuestionAnswerer answer("confirm_overwrite", true);
    QVERIFY(w.queue()->Open("box/s100"));
    w.ShowScreen(hoi::filter::FilterWindow::kContacts);
    QCoreApplication::processEvents();
    QCOMPARE(w.picker()->Selected(), std::vector<int>{hoi::body::PartId("torso")});
    w.picker()->Toggle(hoi::body::PartId("head"));
    QCOMPARE(answer.answered(), 0);
    auto st = hoi::store::AnnotationStore::Open(fx.store);
    QCOMPARE(Present(st.LatestAnnotatedContactParts("box/s100")).author.annotator, std::string("alice"));
    // bob's contacts, saved in this store: replacing them asks.
    QVERIFY(w.queue()->Open("box/s001"));
    w.ShowScreen(hoi::filter::FilterWindow::kContacts);
    QCoreApplication::processEvents();
    w.picker()->Toggle(hoi::body::PartId("torso"));
    QTRY_COMPARE(answer.answered(), 1);
    QVERIFY2(answer.last_text().contains("bob"), qPrintable(answer.last_text()));
    QCOMPARE(Present(st.LatestAnnotatedContactParts("box/s001")).author.annotator, std::string("alice"));
  }

  // Review in hoi-align: the reviewer's queue lists the finished samples only; one key rejects
  // with a preset reason and moves on, one key approves; the rejected sample is back in the
  // annotator's queue with the reason on screen until it is saved anew.
  void alignReviewRejectSendsTheSampleBackWithTheReason() {
    const auto fx = PassedFixture("team_review_align");
    {
      hoi::align::AlignWindow alice(AlignOpts(fx, "alice"));
      for (const char* n : {"box/s000", "box/s001"}) {
        QVERIFY(alice.queue()->Open(n));
        alice.Step(hoi::align::AlignWindow::Op::kTranslate, 0, +1, false);
        alice.Save();
        QVERIFY2(alice.last_status().startsWith("saved"), qPrintable(alice.last_status()));
      }
    }
    auto opts = AlignOpts(fx, "rita");
    opts.review = true;
    hoi::align::AlignWindow rita(opts);
    ShowAndWait(rita);
    QTRY_VERIFY_WITH_TIMEOUT(!rita.scoring_pending(), 60000);
    QStringList listed = rita.queue()->listed();
    listed.sort();
    QCOMPARE(listed, (QStringList{"box/s000", "box/s001"}));  // s002 is not finished
    QVERIFY(rita.queue()->Open("box/s000"));
    QVERIFY(rita.review_panel()->label()->text().contains("by alice"));
    rita.Save();  // a reviewer saves no pose
    QVERIFY(rita.last_status().startsWith("review mode"));
    QElapsedTimer step;
    step.start();
    QTest::keyClick(&rita, Qt::Key_1, Qt::ControlModifier);  // reject: preset 1
    QTRY_COMPARE(rita.shown_sample(), QString("box/s001"));  // moved on to the next awaiting review
    qInfo("review step (reject key → next sample shown): %lld ms", static_cast<long long>(step.elapsed()));
    QTest::keyClick(&rita, Qt::Key_Y);  // approve
    auto st = hoi::store::AnnotationStore::Open(fx.store);
    QTRY_COMPARE(hoi::store::ReviewStatusOf(st, "box/s001", "align").state, hoi::store::ReviewState::kApproved);
    const auto s0 = hoi::store::ReviewStatusOf(st, "box/s000", "align");
    QCOMPARE(s0.state, hoi::store::ReviewState::kRejected);
    const QString preset = hoi::gui::ReviewPanel::PresetReasons("align").at(0);
    QCOMPARE(QString::fromStdString(Present(s0.review).reason), preset);
    QCOMPARE(s0.review->annotator, std::string("alice"));
    QCOMPARE(s0.review->reviewer, std::string("rita"));
    QVERIFY(rita.queue()->state("box/s000").done);  // reviewed
    const auto counts = hoi::store::ReviewCounts(st, "align");
    QCOMPARE(counts.at("rejected"), std::int64_t(1));
    QCOMPARE(counts.at("approved"), std::int64_t(1));
    QCOMPARE(counts.at("unfinished"), std::int64_t(1));

    hoi::align::AlignWindow alice(AlignOpts(fx, "alice"));
    ShowAndWait(alice);
    const auto state = alice.queue()->state("box/s000");
    QVERIFY(!state.done);
    QVERIFY2(state.review.contains(preset), qPrintable(state.review));
    QVERIFY(alice.queue()->state("box/s001").done);
    QVERIFY(alice.queue()->Open("box/s000"));
    QVERIFY(alice.review_panel()->toolbar()->isVisible());
    QVERIFY2(alice.review_panel()->label()->text().contains(preset), qPrintable(alice.review_panel()->label()->text()));
    QVERIFY(alice.queue()->current_label()->text().contains("rejected by rita"));
    alice.Step(hoi::align::AlignWindow::Op::kTranslate, 2, +1, false);
    alice.Save();
    QVERIFY(!alice.review_panel()->toolbar()->isVisible());
    const auto again = hoi::store::ReviewStatusOf(st, "box/s000", "align");
    QCOMPARE(again.state, hoi::store::ReviewState::kPending);
    QVERIFY(again.resubmitted);
    QVERIFY(alice.queue()->state("box/s000").done);
  }

  // Review in hoi-filter with a written reason: Ctrl+E, the text, Return.
  void filterReviewRejectWithAWrittenReason() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("team_review_filter"));
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      st.SetDecision("box/s001", DecisionTarget::kHuman, Decision::kPass, "alice");
      st.SetDecision("box/s001", DecisionTarget::kObject, Decision::kPass, "alice");
    }
    hoi::gui_test::SaveMaskAndContacts(fx.store, "box/s001", "alice");  // every step done
    auto opts = hoi::gui_test::FilterOptionsFor(fx, "rita");
    opts.review = true;
    hoi::filter::FilterWindow rita(opts);
    ShowAndWait(rita);
    QCOMPARE(rita.queue()->listed(), (QStringList{"box/s001"}));
    QVERIFY(rita.OpenFirst());
    rita.Pass();  // a reviewer changes nothing
    QVERIFY(rita.last_status().startsWith("review mode"));
    QTest::keyClick(&rita, Qt::Key_E, Qt::ControlModifier);
    QTRY_VERIFY(rita.review_panel()->reason_field()->hasFocus());
    QTest::keyClicks(rita.review_panel()->reason_field(), "the object is a chair, not a box");
    QTest::keyClick(rita.review_panel()->reason_field(), Qt::Key_Return);
    auto st = hoi::store::AnnotationStore::Open(fx.store);
    const auto status = hoi::store::ReviewStatusOf(st, "box/s001", "filter");
    QCOMPARE(status.state, hoi::store::ReviewState::kRejected);
    QCOMPARE(Present(status.review).reason, std::string("the object is a chair, not a box"));
    QVERIFY(!rita.review_panel()->reason_field()->hasFocus());
    QCOMPARE(st.AuditLog("box/s001").back().action, std::string("add_review"));
    QCOMPARE(st.DecisionHistory("box/s001", DecisionTarget::kHuman).size(), size_t(1));  // untouched

    hoi::filter::FilterWindow alice(hoi::gui_test::FilterOptionsFor(fx, "alice"));
    QVERIFY(!alice.queue()->state("box/s001").done);
    QVERIFY(alice.queue()->state("box/s001").review.contains("chair"));
  }

  // Samples assigned to two annotators (hoi-store assign --overlap 1) are annotated by each:
  // what alice did is not "done" for bob, and his decision needs no confirmation.
  void doublyAssignedSamplesAreDoneForEachAnnotatorSeparately() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("team_double"));
    {
      auto st = hoi::store::AnnotationStore::Open(fx.store);
      hoi::store::AssignSamples(st, {{"alice", "bob"}, 1.0, 5}, "lead");
      st.SetDecision("box/s000", DecisionTarget::kHuman, Decision::kPass, "alice");
      st.SetDecision("box/s000", DecisionTarget::kObject, Decision::kPass, "alice");
    }
    hoi::gui_test::SaveMaskAndContacts(fx.store, "box/s000", "alice");
    hoi::filter::FilterWindow bob(hoi::gui_test::FilterOptionsFor(fx, "bob"));
    QVERIFY(!bob.queue()->state("box/s000").done);
    QVERIFY(bob.queue()->state("box/s000").status.contains("double annotation"));
    QVERIFY(bob.queue()->NextUnfinished());
    QCOMPARE(bob.current_sample(), QString("box/s000"));
    bob.ShowScreen(hoi::filter::FilterWindow::kHuman);
    bob.Delete();  // no question: independent double annotation
    QVERIFY2(bob.last_status().startsWith("saved"), qPrintable(bob.last_status()));
    QVERIFY(bob.queue()->state("box/s000").done);
    hoi::filter::FilterWindow alice(hoi::gui_test::FilterOptionsFor(fx, "alice"));
    QVERIFY(alice.queue()->state("box/s000").done);
    QVERIFY(!alice.queue()->state("box/s001").done);
  }

  // hoi-align on a store where nothing passed filtering says why the queue is empty and what to
  // do; Ctrl+Q closes the window (and releases nothing it does not hold).
  void emptyQueueSaysWhyAndCtrlQQuits() {
    const auto fx = hoi::gui_test::MakeGuiFixture(TestRoot("team_empty"));
    hoi::align::AlignWindow w(AlignOpts(fx, "alice"));
    ShowAndWait(w);
    QVERIFY(!w.OpenFirst());
    QVERIFY2(w.last_status().contains("passed filtering") && w.last_status().contains("--all"),
             qPrintable(w.last_status()));
    QVERIFY(w.queue()->current_label()->text().contains("no sample open"));
    QTest::keyClick(&w, Qt::Key_Q, Qt::ControlModifier);
    QTRY_VERIFY(!w.isVisible());
  }
};

QTEST_MAIN(TeamTest)
#include "team_test.moc"
