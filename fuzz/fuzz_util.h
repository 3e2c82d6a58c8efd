#pragma once
// Shared by the fuzz targets: the input as a file (for readers that take a path), in a
// per-process folder under $TMPDIR that is reused for every input and removed at exit.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace hoi::fuzz {

inline std::filesystem::path InputFile(const std::uint8_t* data, std::size_t size, const std::string& name) {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    static std::filesystem::path d =
        std::filesystem::path(tmp ? tmp : "/tmp") / ("hoi_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);  // libFuzzer ends with exit()
    });
    return d;
  }();
  const std::filesystem::path p = dir / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

}  // namespace hoi::fuzz
