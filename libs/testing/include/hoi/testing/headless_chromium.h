#pragma once
// Loads a self-contained HTML report in Debian's headless Chromium and reads back what the
// browser laid out: the JSON of the page's <pre id="render-check"> (hoi/core/html.h,
// HtmlRenderCheck), filled by the page's script after layout.
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "hoi/testing/run_command.h"

namespace hoi::testing {

// The Chromium binary, or empty when none is installed (scripts/setup.sh installs `chromium`).
inline std::string FindChromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (std::filesystem::exists(c)) return c;
  return {};
}

struct RenderedPage {
  RunResult run;         // the browser's exit status and its output (the DOM after the scripts)
  nlohmann::json facts;  // the render-check JSON; null when the page has none
};

// Renders `html` with `chromium` (a fresh profile in `profile_dir`, no network, at most 60 s).
inline RenderedPage RenderInChromium(const std::string& chromium, const std::filesystem::path& html,
                                     const std::filesystem::path& profile_dir) {
  std::filesystem::create_directories(profile_dir);
  RenderedPage page;
  page.run = RunCommand(
      fmt::format("timeout 60 {} --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                  "--disable-background-networking --disable-component-update --disable-sync --user-data-dir={} "
                  "--dump-dom file://{} 2>/dev/null",
                  chromium, profile_dir.string(), std::filesystem::absolute(html).string()));
  const std::string& dom = page.run.output;
  const std::size_t at = dom.find("<pre id=\"render-check\" hidden=\"\">");
  if (at == std::string::npos) return page;
  const std::size_t begin = dom.find('>', at) + 1, end = dom.find("</pre>", begin);
  page.facts = nlohmann::json::parse(dom.substr(begin, end - begin), nullptr, /*allow_exceptions=*/false);
  return page;
}

}  // namespace hoi::testing
