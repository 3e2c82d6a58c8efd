#include "hoi/gui/scene_prefetcher.h"

#include <algorithm>
#include <optional>

#include "hoi/gui/store_options.h"

namespace hoi::gui {

ScenePrefetcher::ScenePrefetcher(std::filesystem::path store, std::vector<std::string> stage_preference,
                                 Prepare prepare, QObject* parent)
    : QObject(parent),
      store_path_(std::move(store)),
      stages_(std::move(stage_preference)),
      prepare_(std::move(prepare)),
      worker_([this] { Run(); }) {}

ScenePrefetcher::~ScenePrefetcher() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

void ScenePrefetcher::Want(const std::vector<std::string>& samples) {
  {
    std::lock_guard lock(mutex_);
    wanted_ = samples;
    for (auto it = done_.begin(); it != done_.end();) {
      it = std::find(wanted_.begin(), wanted_.end(), it->first) == wanted_.end() ? done_.erase(it) : std::next(it);
    }
  }
  changed_.notify_all();
}

std::shared_ptr<PreparedScene> ScenePrefetcher::Take(const store::AnnotationStore& store, const std::string& sample) {
  Slot slot;
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return stop_ || in_progress_ != sample; });
    const auto it = done_.find(sample);
    if (it == done_.end()) return nullptr;
    slot = std::move(it->second);
    done_.erase(it);
    wanted_.erase(std::remove(wanted_.begin(), wanted_.end(), sample), wanted_.end());
  }
  if (slot.error || !slot.ready) return nullptr;  // the caller's own load reports the problem
  if (slot.ready->basis != SceneBasis(store, sample, stages_)) return nullptr;  // changed since
  return slot.ready;
}

bool ScenePrefetcher::pending() const {
  std::lock_guard lock(mutex_);
  if (!in_progress_.empty()) return true;
  return std::any_of(wanted_.begin(), wanted_.end(), [&](const std::string& s) { return !done_.count(s); });
}

int ScenePrefetcher::prepared_count() const {
  std::lock_guard lock(mutex_);
  return prepared_count_;
}

void ScenePrefetcher::Run() {
  std::optional<store::AnnotationStore> store;
  while (true) {
    std::string next;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] {
        return stop_ ||
               std::any_of(wanted_.begin(), wanted_.end(), [&](const std::string& s) { return !done_.count(s); });
      });
      if (stop_) return;
      next = *std::find_if(wanted_.begin(), wanted_.end(), [&](const std::string& s) { return !done_.count(s); });
      in_progress_ = next;
    }
    Slot slot;
    try {
      if (!store) {
        store::OpenOptions read_only = WindowStoreOptions();
        read_only.readonly = true;
        store.emplace(store::AnnotationStore::Open(store_path_, read_only));
      }
      auto p = std::make_shared<PreparedScene>();
      p->basis = SceneBasis(*store, next, stages_);
      p->scene = LoadSampleScene(*store, next, stages_);
      if (prepare_) p->extras = prepare_(p->scene);
      slot.ready = std::move(p);
    } catch (...) {
      slot.error = std::current_exception();
    }
    {
      std::lock_guard lock(mutex_);
      in_progress_.clear();
      ++prepared_count_;
      if (std::find(wanted_.begin(), wanted_.end(), next) != wanted_.end()) done_[next] = std::move(slot);
    }
    changed_.notify_all();
  }
}

}  // namespace hoi::gui
