#include "hoi/core/temp_dir.h"

#include <unistd.h>

#include <system_error>

#include "hoi/core/error.h"
#include "hoi/core/ids.h"

namespace hoi {

ScopedTempDir::ScopedTempDir(const std::string& prefix) {
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
  HOI_CHECK(!ec, "no temporary folder: {}", ec.message());
  path_ = base / (prefix + "_" + std::to_string(::getpid()) + "_" + NewId());
  std::filesystem::create_directories(path_, ec);
  HOI_CHECK(!ec, "cannot create the temporary folder {}: {}", path_.string(), ec.message());
}

ScopedTempDir::~ScopedTempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace hoi
