#pragma once
// Progress and cancellation for long jobs, driven the same way from CLIs, apps and tests.

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

namespace hoi {

// A cancel flag shared between a controller and the job; cheap to copy.
class CancelToken {
 public:
  CancelToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}
  void Cancel() { flag_->store(true); }
  bool Cancelled() const { return flag_->load(); }

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};

// done of total items finished; `what` names the current item (may be empty).
using ProgressCallback = std::function<void(std::size_t done, std::size_t total, const std::string& what)>;

// A progress callback that prints "label: done/total (what)" on stderr, at most ~10 times a
// second and always for the last item; quiet when stderr is not a terminal unless `always`.
ProgressCallback StderrProgress(std::string label, bool always = false);

}  // namespace hoi
