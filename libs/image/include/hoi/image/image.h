#pragma once
// Images, masks and depth maps on cv::Mat. Conventions:
//  - colour images are CV_8UC3 in RGB order (converted on read/write; OpenCV's BGR never leaks);
//  - masks are CV_8UC1 with values 0 or 255 (foreground = stored value > 127, so JPEG data
//    named .png and its compression noise are handled);
//  - depth maps are CV_32FC1 in metres, 0 = no depth.

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>

namespace hoi::image {

// Most pixels (width × height) an image file may declare before it is refused undecoded:
// 100 megapixels (a 10000×10000 photo; decoding takes 1 byte per pixel and channel).
inline constexpr std::int64_t kMaxImagePixels = 100'000'000;

struct ImageSize {
  int width = 0, height = 0;  // pixels
};
// The size an image file declares in its header (PNG IHDR, JPEG SOFn, BMP), read without
// decoding; nullopt for another format or a header too short to say.
std::optional<ImageSize> HeaderImageSize(std::span<const std::uint8_t> bytes);

// Every reader below refuses, before decoding, a file whose header declares more than
// `max_pixels` pixels (hoi::Error naming the file, the size and the limit); a format whose
// header is not read is checked after decoding.

// Reads an image file of any format OpenCV decodes (by content, not by extension) → RGB.
// Throws hoi::Error naming the file when missing or undecodable.
cv::Mat ReadRgb(const std::filesystem::path& path, std::int64_t max_pixels = kMaxImagePixels);
// Writes RGB (CV_8UC3) or grey (CV_8UC1) as PNG/JPEG by extension, atomically.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image);

// Reads a mask: grey (or colour → grey) of any encoding, thresholded value > 127 → 255.
cv::Mat ReadMask(const std::filesystem::path& path, std::int64_t max_pixels = kMaxImagePixels);
// Same, and checks the size equals width×height; the error names the file and both sizes.
cv::Mat ReadMask(const std::filesystem::path& path, int width, int height, std::int64_t max_pixels = kMaxImagePixels);
// Thresholds any CV_8UC1/CV_8UC3 image with the > 127 rule.
cv::Mat BinarizeMask(const cv::Mat& grey);
// Throws hoi::Error "<what>: size WxH does not match the image WxH" when sizes differ.
void CheckSameSize(const cv::Mat& m, int width, int height, const std::string& what);

// Depth encoding of depth.png: 16-bit unsigned with `scale` metres per unit (default mm).
struct DepthEncoding {
  double metres_per_unit = 0.001;
};
cv::Mat ReadDepth(const std::filesystem::path& path, DepthEncoding enc = {}, std::int64_t max_pixels = kMaxImagePixels);
void WriteDepth(const std::filesystem::path& path, const cv::Mat& depth_m, DepthEncoding enc = {});

// Number of foreground pixels (value > 127), and intersection-over-union of two same-size grey
// 8-bit masks (foreground = value > 127). Two empty masks give `both_empty`: 1 where they are
// annotations that agree (the apps, the store), 0 for the evaluator's projection IoU
// (docs/metrics.md §6: nothing projected onto an empty mask earns no credit).
int CountForeground(const cv::Mat& mask);
double MaskIoU(const cv::Mat& a, const cv::Mat& b, double both_empty = 1.0);

// Mean structural similarity of two float images in [0,1] (11×11 Gaussian window, σ = 1.5,
// C1 = 0.01², C2 = 0.03²), averaged over channels.
double Ssim(const cv::Mat& a, const cv::Mat& b);

}  // namespace hoi::image
