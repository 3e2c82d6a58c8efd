#include "hoi/image/image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hoi/core/error.h"
#include "hoi/core/file.h"
#include "hoi/core/temp_dir.h"
#include "hoi/testing/errors.h"
#include "hoi/testing/test_data.h"

namespace hoi::image {
namespace {

using hoi::testing::ErrorOf;

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ImageTest : public ::testing::Test {
 protected:
  ScopedTempDir tmp_{"hoi_image_test"};
  const fs::path dir_ = tmp_.path();
};

// A grey disc with soft (noisy) edges, as masks come out of JPEG compression.
cv::Mat DiscMask(int w, int h) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
  cv::circle(m, cv::Point(w / 2, h / 2), std::min(w, h) / 3, cv::Scalar(255), cv::FILLED);
  return m;
}

TEST_F(ImageTest, RgbRoundTripKeepsChannelOrder) {
  cv::Mat rgb(5, 7, CV_8UC3, cv::Scalar(0, 0, 0));
  rgb.at<cv::Vec3b>(2, 3) = cv::Vec3b(250, 10, 20);  // red in RGB
  const fs::path p = dir_ / "a.png";
  WriteImage(p, rgb);
  cv::Mat back = ReadRgb(p);
  ASSERT_EQ(back.type(), CV_8UC3);
  ASSERT_EQ(back.cols, 7);
  ASSERT_EQ(back.rows, 5);
  EXPECT_EQ(back.at<cv::Vec3b>(2, 3), cv::Vec3b(250, 10, 20));
  EXPECT_EQ(cv::norm(back, rgb, cv::NORM_INF), 0.0);
  // The file itself is BGR as OpenCV stores it: the red channel must be the third one.
  cv::Mat raw = cv::imread(p.string(), cv::IMREAD_COLOR);
  EXPECT_EQ(raw.at<cv::Vec3b>(2, 3), cv::Vec3b(20, 10, 250));
  // No temporary files remain after the atomic write.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST_F(ImageTest, JpegDataNamedPngIsDecodedByContent) {
  // Encode a mask as JPEG but give it a .png name, like the dataset's person_mask.png.
  cv::Mat mask = DiscMask(64, 48);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", mask, jpeg, {cv::IMWRITE_JPEG_QUALITY, 60}));
  const fs::path p = dir_ / "person_mask.png";
  WriteFileAtomic(p, std::string_view(reinterpret_cast<const char*>(jpeg.data()), jpeg.size()));
  // JPEG noise: the decoded grey values include some strictly between 0 and 255.
  cv::Mat grey = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  int noisy = 0;
  for (int r = 0; r < grey.rows; ++r)
    for (int c = 0; c < grey.cols; ++c) noisy += grey.at<uchar>(r, c) > 0 && grey.at<uchar>(r, c) < 255;
  ASSERT_GT(noisy, 0);

  cv::Mat read = ReadMask(p, 64, 48);
  ASSERT_EQ(read.type(), CV_8UC1);
  int non_binary = 0, disagree = 0;
  for (int r = 0; r < read.rows; ++r) {
    for (int c = 0; c < read.cols; ++c) {
      const uchar v = read.at<uchar>(r, c);
      non_binary += v != 0 && v != 255;
      disagree += (v == 255) != (grey.at<uchar>(r, c) > 127);
    }
  }
  EXPECT_EQ(non_binary, 0);
  EXPECT_EQ(disagree, 0);
  EXPECT_NEAR(MaskIoU(read, mask), 1.0, 0.03);
  // ReadRgb decodes it too despite the name.
  EXPECT_EQ(ReadRgb(p).cols, 64);
}

TEST_F(ImageTest, ThresholdIsStrictlyAbove127) {
  cv::Mat g(1, 4, CV_8UC1);
  g.at<uchar>(0, 0) = 0;
  g.at<uchar>(0, 1) = 127;
  g.at<uchar>(0, 2) = 128;
  g.at<uchar>(0, 3) = 254;
  cv::Mat m = BinarizeMask(g);
  EXPECT_EQ(m.at<uchar>(0, 0), 0);
  EXPECT_EQ(m.at<uchar>(0, 1), 0);
  EXPECT_EQ(m.at<uchar>(0, 2), 255);
  EXPECT_EQ(m.at<uchar>(0, 3), 255);
  EXPECT_EQ(CountForeground(m), 2);
  // Colour input is converted to grey first.
  cv::Mat c(1, 2, CV_8UC3);
  c.at<cv::Vec3b>(0, 0) = cv::Vec3b(200, 200, 200);
  c.at<cv::Vec3b>(0, 1) = cv::Vec3b(100, 100, 100);
  cv::Mat mc = BinarizeMask(c);
  EXPECT_EQ(mc.at<uchar>(0, 0), 255);
  EXPECT_EQ(mc.at<uchar>(0, 1), 0);
}

TEST_F(ImageTest, WrongSizeMaskNamesFileAndBothSizes) {
  const fs::path p = dir_ / "object_mask.png";
  WriteImage(p, DiscMask(30, 20));
  const std::string msg = ErrorOf([&] { ReadMask(p, 800, 426); });
  EXPECT_THAT(msg, HasSubstr("object_mask.png"));
  EXPECT_THAT(msg, HasSubstr("30x20"));
  EXPECT_THAT(msg, HasSubstr("800x426"));
  EXPECT_NO_THROW(ReadMask(p, 30, 20));
}

TEST_F(ImageTest, MissingFileIsNamed) {
  const fs::path p = dir_ / "nope.png";
  const std::string msg = ErrorOf([&] { ReadRgb(p); });
  EXPECT_THAT(msg, HasSubstr("nope.png"));
  EXPECT_THAT(msg, HasSubstr("not found"));
  EXPECT_THAT(ErrorOf([&] { ReadMask(p); }), HasSubstr("nope.png"));
  EXPECT_THAT(ErrorOf([&] { ReadDepth(p); }), HasSubstr("nope.png"));
}

TEST_F(ImageTest, UndecodableFileIsNamed) {
  const fs::path p = dir_ / "garbage.png";
  WriteFileAtomic(p, "this is not an image at all, just text");
  const std::string msg = ErrorOf([&] { ReadRgb(p); });
  EXPECT_THAT(msg, HasSubstr("garbage.png"));
  EXPECT_THAT(msg, HasSubstr("cannot decode"));
  EXPECT_THAT(ErrorOf([&] { ReadMask(p); }), HasSubstr("cannot decode"));
  // A truncated PNG (valid signature, half the data) is reported as well.
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", DiscMask(64, 64), png));
  const fs::path t = dir_ / "truncated.png";
  WriteFileAtomic(t, std::string_view(reinterpret_cast<const char*>(png.data()), 40));
  EXPECT_THAT(ErrorOf([&] { ReadMask(t); }), HasSubstr("truncated.png"));
  const fs::path e = dir_ / "empty.png";
  WriteFileAtomic(e, "");
  EXPECT_THAT(ErrorOf([&] { ReadRgb(e); }), HasSubstr("empty.png"));
}

TEST_F(ImageTest, WriteFailureLeavesPreviousFile) {
  const fs::path p = dir_ / "keep.png";
  WriteImage(p, DiscMask(16, 16));
  const std::string before = ReadFileToString(p);
  // Unsupported pixel type: nothing is written.
  cv::Mat bad(4, 4, CV_32FC2, cv::Scalar(0.5, 0.5));
  EXPECT_THROW(WriteImage(p, bad), hoi::Error);
  EXPECT_EQ(ReadFileToString(p), before);
  EXPECT_THAT(ErrorOf([&] { WriteImage(dir_ / "x.gifx", DiscMask(4, 4)); }), HasSubstr("x.gifx"));
}

TEST_F(ImageTest, DepthRoundTripMillimetres) {
  cv::Mat d(3, 4, CV_32FC1, cv::Scalar(0));
  d.at<float>(0, 0) = 28.539f;
  d.at<float>(1, 2) = 1.0f;
  d.at<float>(2, 3) = 65.535f;
  const fs::path p = dir_ / "depth.png";
  WriteDepth(p, d);
  cv::Mat raw = cv::imread(p.string(), cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<std::uint16_t>(0, 0), 28539);
  EXPECT_EQ(raw.at<std::uint16_t>(2, 3), 65535);
  cv::Mat back = ReadDepth(p);
  ASSERT_EQ(back.type(), CV_32FC1);
  EXPECT_NEAR(back.at<float>(0, 0), 28.539, 1e-5);
  EXPECT_NEAR(back.at<float>(1, 2), 1.0, 1e-6);
  EXPECT_EQ(back.at<float>(0, 1), 0.0f);
  // Another encoding: 0.1 mm per unit.
  WriteDepth(p, d * 0.1, DepthEncoding{0.0001});
  EXPECT_NEAR(ReadDepth(p, DepthEncoding{0.0001}).at<float>(0, 0), 2.8539, 1e-5);
  // Out-of-range and NaN depths are rejected and name the pixel.
  d.at<float>(1, 1) = 70.0f;
  EXPECT_THAT(ErrorOf([&] { WriteDepth(dir_ / "bad.png", d); }), HasSubstr("(1, 1)"));
  d.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT(ErrorOf([&] { WriteDepth(dir_ / "bad.png", d); }), HasSubstr("bad.png"));
  EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
  // An 8-bit image is not a depth map.
  WriteImage(dir_ / "grey.png", DiscMask(4, 4));
  EXPECT_THAT(ErrorOf([&] { ReadDepth(dir_ / "grey.png"); }), HasSubstr("16-bit"));
}

TEST_F(ImageTest, MaskIoUAndCount) {
  cv::Mat a(10, 10, CV_8UC1, cv::Scalar(0)), b(10, 10, CV_8UC1, cv::Scalar(0));
  a(cv::Rect(0, 0, 6, 10)).setTo(255);  // 60 px
  b(cv::Rect(4, 0, 6, 10)).setTo(255);  // 60 px, overlap 20
  EXPECT_EQ(CountForeground(a), 60);
  EXPECT_DOUBLE_EQ(MaskIoU(a, b), 20.0 / 100.0);
  EXPECT_DOUBLE_EQ(MaskIoU(a, a), 1.0);
  cv::Mat c(10, 11, CV_8UC1, cv::Scalar(0));
  EXPECT_THAT(ErrorOf([&] { MaskIoU(a, c); }), HasSubstr("11x10"));
  // Foreground is value > 127: columns of exactly 127 are background, of 128 foreground.
  cv::Mat edge(10, 10, CV_8UC1, cv::Scalar(0));
  edge(cv::Rect(0, 0, 3, 10)).setTo(127);
  edge(cv::Rect(3, 0, 2, 10)).setTo(128);
  EXPECT_EQ(CountForeground(edge), 20);
  cv::Mat only128(10, 10, CV_8UC1, cv::Scalar(0));
  only128(cv::Rect(3, 0, 2, 10)).setTo(255);
  EXPECT_DOUBLE_EQ(MaskIoU(edge, only128), 1.0);
  // Two empty masks: `both_empty` (1 by default; the evaluator's projection IoU passes 0).
  const cv::Mat empty(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_DOUBLE_EQ(MaskIoU(empty, empty), 1.0);
  EXPECT_DOUBLE_EQ(MaskIoU(empty, empty, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(MaskIoU(a, b, 0.0), 20.0 / 100.0);
}

TEST_F(ImageTest, SsimIdentityAndDegradation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  cv::Mat a(32, 40, CV_32FC3);
  for (int r = 0; r < a.rows; ++r)
    for (int c = 0; c < a.cols; ++c) a.at<cv::Vec3f>(r, c) = cv::Vec3f(u(rng), u(rng), u(rng));
  cv::Mat smooth;
  cv::GaussianBlur(a, smooth, cv::Size(0, 0), 4.0);
  EXPECT_NEAR(Ssim(a, a), 1.0, 1e-12);
  EXPECT_NEAR(Ssim(smooth, smooth), 1.0, 1e-12);
  // A constant brightness offset on a constant image: SSIM = (2µxµy + C1) / (µx² + µy² + C1).
  cv::Mat x(20, 20, CV_32FC1, cv::Scalar(0.5)), y(20, 20, CV_32FC1, cv::Scalar(0.7));
  const double c1 = 1e-4;
  EXPECT_NEAR(Ssim(x, y), (2 * 0.5 * 0.7 + c1) / (0.25 + 0.49 + c1), 1e-6);
  // Noise lowers SSIM more than a faint offset does.
  cv::Mat noisy = a.clone();
  cv::Mat noise(a.size(), CV_32FC3);
  cv::randn(noise, 0, 0.2);
  noisy += noise;
  const double s_noise = Ssim(a, noisy);
  const double s_offset = Ssim(a, a + cv::Scalar(0.02, 0.02, 0.02));
  EXPECT_LT(s_noise, 0.9);
  EXPECT_GT(s_offset, 0.99);
  EXPECT_THROW(Ssim(a, x), hoi::Error);
}

TEST(ImageSheepTest, SheepPersonMaskIsJpegAndLoads) {
  const fs::path p = hoi::testing::TestData("open3dhoi/sheep/person_mask.png");
  HOI_SKIP_WITHOUT_TEST_DATA(p);
  // It really is JPEG data (FF D8 signature) despite the name.
  const std::string bytes = ReadFileToString(p);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0xFF);
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0xD8);
  cv::Mat m = ReadMask(p, 800, 426);
  EXPECT_EQ(m.cols, 800);
  EXPECT_EQ(m.rows, 426);
  const int fg = CountForeground(m);
  EXPECT_GT(fg, 1000);
  EXPECT_LT(fg, 800 * 426 / 2);
  cv::Mat rgb = ReadRgb(hoi::testing::TestData("open3dhoi/sheep/image.jpg"));
  CheckSameSize(m, rgb.cols, rgb.rows, "person_mask.png");
}

}  // namespace
}  // namespace hoi::image

namespace hoi::image {
namespace {

TEST(HeaderImageSize, ReadsPngJpegAndBmpHeadersWithoutDecoding) {
  cv::Mat m(23, 37, CV_8UC3, cv::Scalar(10, 20, 30));
  for (const char* ext : {".png", ".jpg", ".bmp"}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(ext, m, bytes)) << ext;
    const auto size = HeaderImageSize(bytes);
    ASSERT_TRUE(size.has_value()) << ext;
    EXPECT_EQ(size->width, 37) << ext;
    EXPECT_EQ(size->height, 23) << ext;
    bytes.resize(std::min<std::size_t>(bytes.size(), 12));  // too short to say
    EXPECT_FALSE(HeaderImageSize(bytes).has_value()) << ext;
  }
  const std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o'};
  EXPECT_FALSE(HeaderImageSize(text).has_value());
}

TEST(HeaderImageSize, ReadersRefuseAnImageOverThePixelLimitBeforeDecoding) {
  ScopedTempDir dir("hoi_image_limit");
  const fs::path p = dir.path() / "big.png";
  WriteImage(p, cv::Mat(30, 40, CV_8UC1, cv::Scalar(255)));
  EXPECT_EQ(ReadMask(p, 1200).cols, 40);
  for (const auto& read : std::vector<std::function<void()>>{[&] { ReadMask(p, 1199); }, [&] { ReadRgb(p, 1199); },
                                                             [&] { ReadMask(p, 40, 30, 1199); }}) {
    EXPECT_THAT(hoi::testing::ErrorOf(read),
                ::testing::HasSubstr(p.string() + ": image of 40x30 pixels is over the limit of 1199"));
  }
}

}  // namespace
}  // namespace hoi::image
