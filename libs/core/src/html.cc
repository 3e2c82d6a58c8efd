#include "hoi/core/html.h"

namespace hoi {

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string HtmlRenderCheck() {
  return "<pre id=\"render-check\" hidden></pre>\n<script>\n(function(){var r={tables:[],plots:[]};"
         "document.querySelectorAll('table').forEach(function(t){var b=t.getBoundingClientRect();"
         "r.tables.push({id:t.id,rows:t.tBodies.length?t.tBodies[0].rows.length:0,w:Math.round(b.width),"
         "h:Math.round(b.height)});});document.querySelectorAll('svg.plot').forEach(function(s){"
         "var b=s.getBoundingClientRect();var m=s.querySelectorAll('.mark');var d=0;m.forEach(function(e){"
         "var q=e.getBBox();if(q.width>0||q.height>0)d++;});r.plots.push({id:s.id,w:Math.round(b.width),"
         "h:Math.round(b.height),marks:m.length,drawn:d});});"
         "document.getElementById('render-check').textContent=JSON.stringify(r);})();\n</script>\n";
}

}  // namespace hoi
