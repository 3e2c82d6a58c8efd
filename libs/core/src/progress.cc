#include "hoi/core/progress.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>

namespace hoi {

ProgressCallback StderrProgress(std::string label, bool always) {
  struct State {
    std::mutex mutex;
    std::chrono::steady_clock::time_point last{};
  };
  auto state = std::make_shared<State>();
  const bool tty = isatty(fileno(stderr)) != 0;
  return [label = std::move(label), state, tty, always](std::size_t done, std::size_t total, const std::string& what) {
    std::lock_guard<std::mutex> lock(state->mutex);
    const auto now = std::chrono::steady_clock::now();
    const bool last = done >= total;
    if (!last && now - state->last < std::chrono::milliseconds(100)) return;
    state->last = now;
    if (!tty && !always && !last && done % 10 != 0) return;
    std::fprintf(stderr, "%s%s: %zu/%zu%s%s%s", tty ? "\r\033[K" : "", label.c_str(), done, total,
                 what.empty() ? "" : " (", what.c_str(), what.empty() ? "" : ")");
    if (!tty || last) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
}

}  // namespace hoi
