#pragma once
// What the hoi-align QtTests share: the fixture with every sample passed by filtering and
// contact parts on box/s000, the window's options for it, and pose comparison.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "align_window.h"
#include "gui_fixture.h"
#include "gui_test_util.h"
#include "hoi/body/part_map.h"
#include "hoi/store/annotation_store.h"

namespace hoi::gui_test {

// The fixture with every sample passed by filtering (except those in `rejected`, whose human
// is deleted); box/s000 has annotated contact parts (the left upper arm, nearest the box), the
// others none.
inline GuiFixture AlignPassedFixture(const char* name, const std::vector<std::string>& rejected = {}) {
  auto fx = MakeGuiFixture(TestRoot(name));
  auto st = store::AnnotationStore::Open(fx.store);
  for (const std::string& s : fx.samples) {
    const bool reject = std::find(rejected.begin(), rejected.end(), s) != rejected.end();
    st.SetDecision(s, store::DecisionTarget::kHuman, reject ? store::Decision::kDelete : store::Decision::kPass,
                   "filterer");
    st.SetDecision(s, store::DecisionTarget::kObject, store::Decision::kPass, "filterer");
  }
  st.SetContactParts(fx.samples[0], {body::PartId("left_upper_arm")}, "hoikit-partmap/1:gui-test-humanoid",
                     store::Author::Annotator("filterer"));
  return fx;
}

inline align::AlignOptions AlignTestOptions(const GuiFixture& fx, const std::string& annotator,
                                            int novel_view_size = 220) {
  align::AlignOptions o;
  o.store = fx.store;
  o.annotator = annotator;
  o.part_map = fx.part_map;
  o.novel_view_size = novel_view_size;
  return o;
}

inline bool SamePose(const geometry::Sim3& a, const geometry::Sim3& b, double tol = 1e-9) {
  return (a.translation - b.translation).norm() < tol && (a.rotation - b.rotation).norm() < tol &&
         std::abs(a.scale - b.scale) < tol;
}

}  // namespace hoi::gui_test
