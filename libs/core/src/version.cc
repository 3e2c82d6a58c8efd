#include "hoi/core/version.h"

#include <fmt/format.h>

#include <cstdlib>

#include "hoi/core/error.h"

namespace hoi {

namespace internal {
// Defined in the generated version_data.cc (cmake/HoiWriteVersion.cmake).
extern const char* const kProjectVersion;
extern const char* const kGitDescription;
}  // namespace internal

namespace fs = std::filesystem;

namespace {

std::string SearchedText(const std::vector<fs::path>& dirs) {
  std::string s;
  for (const auto& d : dirs) s += (s.empty() ? "" : ", ") + d.string();
  return s.empty() ? "(no folder: the executable's path is unknown)" : s;
}

}  // namespace

std::string ProjectVersion() { return internal::kProjectVersion; }

std::string GitDescription() { return internal::kGitDescription; }

std::string Version() {
  const std::string git = GitDescription();
  return git.empty() ? ProjectVersion() : fmt::format("{} (git {})", ProjectVersion(), git);
}

std::string VersionText(const std::string& tool) {
  const auto dir = FindResourceDir();
  return fmt::format("{} {}\nresources: {}", tool, Version(),
                     dir ? dir->string() : "not found (searched " + SearchedText(ResourceSearchPath()) + ")");
}

std::vector<fs::path> ResourceSearchPath() {
  if (const char* env = std::getenv("HOI_RESOURCE_DIR"); env != nullptr && *env != '\0') return {fs::path(env)};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path dir = exe.parent_path();
  return {(dir / ".." / "share" / "hoikit").lexically_normal(),
          (dir / ".." / ".." / "share" / "hoikit").lexically_normal()};
}

std::optional<fs::path> FindResourceDir() {
  for (const auto& d : ResourceSearchPath()) {
    std::error_code ec;
    if (fs::is_regular_file(d / "body_parts.json", ec)) return d;
  }
  return std::nullopt;
}

fs::path ResourcePath(const std::string& relative) {
  const auto dir = FindResourceDir();
  HOI_CHECK(dir.has_value(), "resource {}: no hoikit resource folder (searched {}; set HOI_RESOURCE_DIR)", relative,
            SearchedText(ResourceSearchPath()));
  const fs::path p = *dir / relative;
  std::error_code ec;
  HOI_CHECK(fs::is_regular_file(p, ec), "resource {}: {} does not exist", relative, p.string());
  return p;
}

}  // namespace hoi
