#pragma once
// A fresh, empty folder under the system temp dir (std::filesystem::temp_directory_path()),
// removed with everything in it when the object goes away. Names are
// "<prefix>_<pid>_<random id>", so parallel processes (ctest -j) and repeated runs never meet.

#include <filesystem>
#include <string>

namespace hoi {

class ScopedTempDir {
 public:
  // Creates the folder; throws hoi::Error naming it when that fails.
  explicit ScopedTempDir(const std::string& prefix = "hoi");
  ~ScopedTempDir();  // removes the folder (errors ignored)
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // path() / name
  std::filesystem::path operator/(const std::filesystem::path& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace hoi
