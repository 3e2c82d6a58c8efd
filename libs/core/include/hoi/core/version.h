#pragma once
// hoikit's version, and where an installed or built tool finds its shared resources.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hoi/core/ids.h"  // hoi::Version()

namespace hoi {

// CMake's project version, e.g. "0.1.0".
std::string ProjectVersion();
// `git describe --tags --always --dirty` of the checkout the binary was built from (e.g.
// "e93ae7b-dirty"); empty when it was built outside a git checkout (a source tarball).
std::string GitDescription();
// The text of `<tool> --version`: "<tool> <Version()>" and a second line "resources: <dir>"
// (or "resources: not found (searched …)").
std::string VersionText(const std::string& tool);

// Folders searched for the shared resources (body_parts.json, optimizer/, schemas/), in order:
// $HOI_RESOURCE_DIR alone when set; else <exe dir>/../share/hoikit (an installed tool:
// <prefix>/bin/<tool>) and <exe dir>/../../share/hoikit (the build tree:
// build/<preset>/apps/<tool>/<tool>, staged there by the build). Never the source tree.
std::vector<std::filesystem::path> ResourceSearchPath();
// The first folder of ResourceSearchPath() that holds body_parts.json; nullopt when none does.
std::optional<std::filesystem::path> FindResourceDir();
// `relative` (e.g. "body_parts.json", "optimizer/presets/full.json") in the resource folder.
// Throws hoi::Error naming `relative` and every folder searched when there is no resource
// folder or the file is not in it.
std::filesystem::path ResourcePath(const std::string& relative);

}  // namespace hoi
