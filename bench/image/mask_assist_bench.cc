// Mask assist (image::AssistMask, GrabCut) on the real Open3DHOI sheep (../shared/testdata,
// 800×426): from the object mask eroded by 6 px with its bounding box, as hoi-filter's Ctrl+R
// runs it; by GrabCut iterations. Run: build/.../bench/image/bench_image [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "hoi/image/image.h"
#include "hoi/image/mask_assist.h"

namespace {

namespace fs = std::filesystem;

struct Sheep {
  cv::Mat photo, rough;
  cv::Rect box;
};

const Sheep* LoadSheep() {
  static const Sheep* sheep = []() -> const Sheep* {
    const fs::path dir = fs::path(HOI_TESTDATA_DIR) / "open3dhoi/sheep";
    if (!fs::exists(dir / "image.jpg")) return nullptr;
    auto* s = new Sheep;
    s->photo = hoi::image::ReadRgb(dir / "image.jpg");
    const cv::Mat mask = hoi::image::ReadMask(dir / "object_mask.png");
    s->box = cv::boundingRect(mask);
    cv::erode(mask, s->rough, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(13, 13)));
    return s;
  }();
  return sheep;
}

void BM_AssistMaskSheep(benchmark::State& state) {
  const Sheep* s = LoadSheep();
  if (!s) {
    state.SkipWithError("no ../shared/testdata/open3dhoi/sheep");
    return;
  }
  hoi::image::MaskAssistOptions o;
  o.iterations = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(hoi::image::AssistMask(s->photo, s->rough, s->box, cv::Mat(), o));
  state.SetLabel("800x426, box " + std::to_string(s->box.width) + "x" + std::to_string(s->box.height));
}
BENCHMARK(BM_AssistMaskSheep)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
