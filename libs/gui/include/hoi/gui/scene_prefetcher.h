#pragma once
// Background preparation of the samples an annotator will open next, so that moving to the
// next or previous sample does not wait for files, decoding or mesh processing.
//
// A ScenePrefetcher owns one worker thread with its own store connection (an AnnotationStore
// is not shared between threads). The app says which samples it wants ready (Want: the
// neighbours of the open sample, most wanted first); the worker loads each one's SampleScene
// (LoadSampleScene with the app's stage preference) and runs the app's `prepare` function on it
// (decimated meshes, BVHs, CPU renders: anything free of Qt widgets and VTK), keeping at most
// the wanted samples. Take() hands a prepared sample to the GUI thread only while it is still
// what the store holds (its SceneBasis is re-read on the caller's connection); a stale one is
// dropped and the caller loads it itself. A sample still being prepared is waited for (the
// work is already half done), never prepared twice. A preparation that failed (a broken
// sample, or a worker that could not open the store, e.g. a read-only file) is dropped too:
// the caller's own load then reports exactly what it reports without a prefetcher.
#include <QObject>
#include <any>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hoi/gui/sample_scene.h"

namespace hoi::gui {

struct PreparedScene {
  std::string basis;  // SceneBasis when it was loaded
  SampleScene scene;
  std::any extras;  // what the app's prepare function returned
};

class ScenePrefetcher : public QObject {
  Q_OBJECT
 public:
  using Prepare = std::function<std::any(const SampleScene&)>;
  // Opens its own read-only connection to `store` on the worker thread.
  ScenePrefetcher(std::filesystem::path store, std::vector<std::string> stage_preference, Prepare prepare,
                  QObject* parent = nullptr);
  ~ScenePrefetcher() override;  // stops the worker after the sample in progress

  // The samples to have ready, most wanted first; prepared samples not in the list are dropped.
  void Want(const std::vector<std::string>& samples);
  // The prepared sample (waiting while it is in progress), removed from the cache; nullptr when
  // it was not wanted, its preparation failed, or `store` shows it changed since.
  std::shared_ptr<PreparedScene> Take(const store::AnnotationStore& store, const std::string& sample);
  // Work wanted and not yet done (or in progress).
  bool pending() const;
  int prepared_count() const;  // samples prepared since construction (for tests and benchmarks)

 private:
  struct Slot {
    std::shared_ptr<PreparedScene> ready;
    std::exception_ptr error;
  };
  void Run();

  const std::filesystem::path store_path_;
  const std::vector<std::string> stages_;
  const Prepare prepare_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> wanted_;
  std::map<std::string, Slot> done_;
  std::string in_progress_;
  int prepared_count_ = 0;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace hoi::gui
