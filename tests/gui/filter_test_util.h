#pragma once
// What the hoi-filter QtTests share: the window's options on a store made by gui_fixture, and
// opening its first sample on a screen.
#include <QCoreApplication>
#include <QtTest/QtTest>
#include <string>

#include "filter_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"

namespace hoi::gui_test {

// hoi-filter on the fixture's store as `annotator`, with the fixture's part map and template
// library, six object views of `six_view_size` pixels.
inline filter::FilterOptions FilterOptionsFor(const GuiFixture& fx, const std::string& annotator,
                                              int six_view_size = 120) {
  filter::FilterOptions o;
  o.store = fx.store;
  o.annotator = annotator;
  o.templates = fx.templates;
  o.part_map = fx.part_map;
  o.six_view_size = six_view_size;
  return o;
}

// Shows the window (active, ShowAndWait), opens its first sample not done (QVERIFY) and shows
// `screen`.
inline void OpenFirstOn(filter::FilterWindow& w, filter::FilterWindow::Screen screen) {
  ShowAndWait(w);
  QVERIFY(w.OpenFirst());
  w.ShowScreen(screen);
  QCoreApplication::processEvents();
}

}  // namespace hoi::gui_test
