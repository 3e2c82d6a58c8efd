#pragma once
// Pieces shared by the self-contained HTML reports (hoi-eval's report.html, hoi-store stats).
#include <string>

namespace hoi {

// `s` with & < > " escaped, for HTML/SVG text and attribute values.
std::string XmlEscape(const std::string& s);

// A hidden <pre id="render-check"> and the script that fills it, once the page is laid out,
// with what the browser drew: {"tables": [{id, rows (first tbody), w, h}], "plots": [{id (of each
// svg.plot), w, h, marks (elements of class "mark"), drawn (marks with a non-empty box)}]} as
// JSON — for readers' tools and the headless-browser tests (hoi/testing/headless_chromium.h).
std::string HtmlRenderCheck();

}  // namespace hoi
