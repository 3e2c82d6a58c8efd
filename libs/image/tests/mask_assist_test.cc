#include "hoi/image/mask_assist.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/image/image.h"
#include "hoi/testing/errors.h"

namespace hoi::image {
namespace {

using ::testing::HasSubstr;

// A 320×240 photo: a noisy bluish background with a noisy orange object, an L shape (a box and
// a bar, so a convex blob does not fit it), and its true mask.
struct Scene {
  cv::Mat photo, truth;
};

Scene MakeScene() {
  Scene s;
  s.truth = cv::Mat::zeros(240, 320, CV_8UC1);
  cv::rectangle(s.truth, cv::Rect(100, 60, 70, 120), cv::Scalar(255), cv::FILLED);
  cv::rectangle(s.truth, cv::Rect(100, 140, 130, 40), cv::Scalar(255), cv::FILLED);
  s.photo.create(240, 320, CV_8UC3);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 12);
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 320; ++x) {
      const bool fg = s.truth.at<unsigned char>(y, x) != 0;
      const cv::Vec3d base = fg ? cv::Vec3d(220, 130, 40) : cv::Vec3d(60 + 0.2 * x, 90, 170);
      cv::Vec3b& p = s.photo.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<unsigned char>(base[c] + noise(rng));
    }
  }
  return s;
}

TEST(MaskAssist, RecoversAShapeFromARoughEllipse) {
  const Scene s = MakeScene();
  // The seed an annotator would start from: an ellipse that misses the bar's end and spills
  // into the background.
  cv::Mat rough = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  cv::ellipse(rough, cv::Point(150, 125), cv::Size(55, 60), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  const double before = MaskIoU(rough, s.truth);
  ASSERT_LT(before, 0.75);
  const cv::Rect box(95, 55, 140, 130);
  const cv::Mat out = AssistMask(s.photo, rough, box, cv::Mat());
  ASSERT_EQ(out.size(), s.truth.size());
  ASSERT_EQ(out.type(), CV_8UC1);
  EXPECT_GT(MaskIoU(out, s.truth), 0.97) << "rough seed IoU " << before;
  // Values are 0/255 only.
  EXPECT_EQ(cv::countNonZero(out), cv::countNonZero(out == 255));
}

TEST(MaskAssist, StrokesOverrideTheColourModel) {
  const Scene s = MakeScene();
  // The bar's end painted background by the annotator stays background although its colour
  // is the object's; a foreground stroke on the background stays foreground.
  cv::Mat strokes = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  cv::rectangle(strokes, cv::Rect(200, 140, 30, 40), cv::Scalar(kBackgroundStroke), cv::FILLED);
  cv::circle(strokes, cv::Point(60, 60), 4, cv::Scalar(kForegroundStroke), cv::FILLED);
  const cv::Mat out = AssistMask(s.photo, s.truth, cv::Rect(), strokes);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(200, 140, 30, 40))), 0);
  EXPECT_EQ(out.at<unsigned char>(60, 60), 255);
  cv::Mat expected = s.truth.clone();
  expected(cv::Rect(200, 140, 30, 40)).setTo(0);
  EXPECT_GT(MaskIoU(out, expected), 0.95);
}

TEST(MaskAssist, WithoutABoxStartsFromTheStrokesAlone) {
  const Scene s = MakeScene();
  cv::Mat strokes = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  // Two foreground scribbles across the object: their bounding box misses most of it, the
  // grown box and the colour model find the rest of the upright part.
  cv::line(strokes, cv::Point(110, 70), cv::Point(160, 170), cv::Scalar(kForegroundStroke), 5);
  cv::line(strokes, cv::Point(110, 160), cv::Point(220, 160), cv::Scalar(kForegroundStroke), 5);
  MaskAssistOptions o;
  o.box_margin_px = 15;
  const cv::Mat out = AssistMask(s.photo, cv::Mat(), cv::Rect(), strokes, o);
  EXPECT_GT(MaskIoU(out, s.truth), 0.9);
}

TEST(MaskAssist, TheSameInputGivesTheSameMask) {
  const Scene s = MakeScene();
  cv::Mat rough = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  cv::ellipse(rough, cv::Point(150, 125), cv::Size(55, 60), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  const cv::Mat a = AssistMask(s.photo, rough, cv::Rect(95, 55, 140, 130), cv::Mat());
  cv::theRNG().next();  // whatever the caller's generator did in between
  const cv::Mat b = AssistMask(s.photo, rough, cv::Rect(95, 55, 140, 130), cv::Mat());
  EXPECT_EQ(cv::countNonZero(a != b), 0);
}

// The assist runs GrabCut one iteration per call so that it can report and stop between them:
// the mask is the one a single cv::grabCut call of as many iterations gives (same labels, same
// generator seed as AssistMask's), and progress comes once per iteration.
TEST(MaskAssist, IterationByIterationIsOneGrabCutRun) {
  const Scene s = MakeScene();
  cv::Mat rough = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  cv::ellipse(rough, cv::Point(150, 125), cv::Size(55, 60), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  // A box over the whole photo: every pixel is probable, none certain, no context window.
  const cv::Rect all(0, 0, s.photo.cols, s.photo.rows);
  cv::Mat labels(s.photo.size(), CV_8UC1, cv::Scalar(cv::GC_PR_BGD));
  labels.setTo(cv::GC_PR_FGD, rough);
  cv::Mat bgr, bgd, fgd;
  cv::cvtColor(s.photo, bgr, cv::COLOR_RGB2BGR);
  cv::theRNG() = cv::RNG(0x4d41534b);
  cv::grabCut(bgr, labels, cv::Rect(), bgd, fgd, 3, cv::GC_INIT_WITH_MASK);
  const cv::Mat expected = (labels == cv::GC_FGD) | (labels == cv::GC_PR_FGD);

  MaskAssistOptions o;
  o.iterations = 3;
  std::vector<std::size_t> done;
  const cv::Mat out =
      AssistMask(s.photo, rough, all, cv::Mat(), o, [&](std::size_t d, std::size_t total, const std::string&) {
        EXPECT_EQ(total, 3u);
        done.push_back(d);
      });
  EXPECT_EQ(done, (std::vector<std::size_t>{1, 2, 3}));
  ASSERT_EQ(out.size(), expected.size());
  EXPECT_EQ(cv::countNonZero(out != expected), 0);
  EXPECT_GT(cv::countNonZero(out), 1000);
}

// A cancel stops before the next iteration and gives an empty Mat; one set before the start
// runs none.
TEST(MaskAssist, CancelStopsBeforeTheNextIteration) {
  const Scene s = MakeScene();
  CancelToken cancel;
  std::size_t last = 0;
  const cv::Mat out = AssistMask(
      s.photo, s.truth, cv::Rect(95, 55, 140, 130), cv::Mat(), {},
      [&](std::size_t d, std::size_t, const std::string&) {
        last = d;
        if (d == 2) cancel.Cancel();
      },
      cancel);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(last, 2u);
  last = 0;
  EXPECT_TRUE(AssistMask(
                  s.photo, s.truth, cv::Rect(95, 55, 140, 130), cv::Mat(), {},
                  [&](std::size_t d, std::size_t, const std::string&) { last = d; }, cancel)
                  .empty());
  EXPECT_EQ(last, 0u);
}

// Without a rough mask the box alone is something to start from: its inside is probable
// foreground (GrabCut's rectangle mode), and the cut finds the L in it.
TEST(MaskAssist, TheBoxAloneStartsLikeGrabCutsRectangle) {
  const Scene s = MakeScene();
  const cv::Mat out =
      AssistMask(s.photo, cv::Mat::zeros(s.truth.size(), CV_8UC1), cv::Rect(95, 55, 140, 130), cv::Mat());
  const cv::Mat box_only = cv::Mat::zeros(s.truth.size(), CV_8UC1);
  box_only(cv::Rect(95, 55, 140, 130)).setTo(255);
  EXPECT_GT(MaskIoU(out, s.truth), MaskIoU(box_only, s.truth) + 0.1);
  EXPECT_GT(MaskIoU(out, s.truth), 0.9);
}

TEST(MaskAssist, RefusesInputsThatDoNotFit) {
  const Scene s = MakeScene();
  EXPECT_THAT(
      hoi::testing::ErrorOf([&] { AssistMask(s.photo, cv::Mat::zeros(10, 10, CV_8UC1), cv::Rect(), cv::Mat()); }),
      HasSubstr("rough mask is 10x10, the photo 320x240"));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { AssistMask(s.photo, s.truth, cv::Rect(), cv::Mat::zeros(5, 5, CV_8UC1)); }),
              HasSubstr("stroke layer is 5x5"));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { AssistMask(s.photo, cv::Mat(), cv::Rect(), cv::Mat()); }),
              HasSubstr("nothing to start"));
  EXPECT_THAT(hoi::testing::ErrorOf([&] { AssistMask(cv::Mat(), s.truth, cv::Rect(), cv::Mat()); }), HasSubstr("RGB"));
  MaskAssistOptions o;
  o.iterations = 0;
  EXPECT_THAT(hoi::testing::ErrorOf([&] { AssistMask(s.photo, s.truth, cv::Rect(), cv::Mat(), o); }),
              HasSubstr("iterations"));
}

TEST(MaskAssist, AllBackgroundStrokesGiveAnEmptyMask) {
  const Scene s = MakeScene();
  cv::Mat strokes(s.truth.size(), CV_8UC1, cv::Scalar(kBackgroundStroke));
  EXPECT_EQ(cv::countNonZero(AssistMask(s.photo, s.truth, cv::Rect(), strokes)), 0);
}

}  // namespace
}  // namespace hoi::image
