#include "hoi/core/file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "hoi/core/error.h"

namespace hoi {

namespace fs = std::filesystem;

std::string ReadFileToString(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) HOI_THROW("{}: file not found", path.string());
  if (fs::is_directory(path, ec)) HOI_THROW("{}: is a folder, expected a file", path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) HOI_THROW("{}: cannot open for reading: {}", path.string(), std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) HOI_THROW("{}: read error", path.string());
  return ss.str();
}

std::vector<std::uint8_t> ReadFileToBytes(const fs::path& path) {
  const std::string s = ReadFileToString(path);
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

void WriteFileAtomic(const fs::path& path, std::string_view data) { WriteFileAtomic(path, data, {}); }

void WriteFileAtomic(const fs::path& path, std::string_view data, const AtomicWriteOptions& options) {
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) HOI_THROW("{}: cannot create folder {}: {}", path.string(), path.parent_path().string(), ec.message());
  }
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = path.string() + fmt::format(".tmp.{}.{}", ::getpid(), counter++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) HOI_THROW("{}: cannot create {}: {}", path.string(), tmp.string(), std::strerror(errno));
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fs::remove(tmp, ec);
      HOI_THROW("{}: write failed: {}", path.string(), std::strerror(err));
    }
    off += static_cast<std::size_t>(n);
  }
  if ((options.sync && ::fsync(fd) != 0) || ::close(fd) != 0) {
    const int err = errno;
    fs::remove(tmp, ec);
    HOI_THROW("{}: flush failed: {}", path.string(), std::strerror(err));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    HOI_THROW("{}: cannot rename into place: {}", path.string(), ec.message());
  }
}

void SyncFolder(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) HOI_THROW("{}: cannot open folder to sync: {}", folder.string(), std::strerror(errno));
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    HOI_THROW("{}: folder sync failed: {}", folder.string(), std::strerror(err));
  }
  ::close(fd);
}

int JsonNestingDepth(std::string_view text, int stop_above) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > stop_above) return deepest;
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
    }
  }
  return deepest;
}

nlohmann::json ParseJson(std::string_view text, const std::string& what, int max_depth) {
  if (JsonNestingDepth(text, max_depth) > max_depth) {
    HOI_THROW("{}: JSON nested deeper than {} levels (arrays/objects); refused", what, max_depth);
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    HOI_THROW("{}: malformed JSON: {}", what, e.what());
  }
}

nlohmann::json ReadJsonFile(const fs::path& path, int max_depth) {
  return ParseJson(ReadFileToString(path), path.string(), max_depth);
}

void CheckFileSize(const fs::path& path, std::uintmax_t max_bytes, const std::string& option) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) HOI_THROW("{}: cannot read its size: {}", path.string(), ec.message());
  if (size > max_bytes) {
    HOI_THROW("{}: file of {:.1f} MB is over the limit of {:g} MB ({})", path.string(), size / 1e6, max_bytes / 1e6,
              option);
  }
}

void WriteJsonFile(const fs::path& path, const nlohmann::json& value, int indent) {
  WriteFileAtomic(path, value.dump(indent) + "\n");
}

std::string RelativePath(const fs::path& path, const fs::path& root) {
  const fs::path abs_path = fs::weakly_canonical(fs::absolute(path));
  const fs::path abs_root = fs::weakly_canonical(fs::absolute(root));
  const fs::path rel = abs_path.lexically_relative(abs_root);
  HOI_CHECK(!rel.empty() && *rel.begin() != "..", "{}: not under {}", path.string(), root.string());
  return rel.generic_string();
}

}  // namespace hoi
