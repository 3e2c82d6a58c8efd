#include "hoi/image/image.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <vector>

#include "hoi/core/error.h"
#include "hoi/core/file.h"

namespace hoi::image {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void TooManyPixels(const fs::path& path, std::int64_t w, std::int64_t h, std::int64_t max_pixels) {
  HOI_THROW("{}: image of {}x{} pixels is over the limit of {} pixels (--max-image-pixels); not decoded", path.string(),
            w, h, max_pixels);
}

// Decodes the bytes of `path` by content with the given imdecode flags; the header's size is
// checked against max_pixels first.
cv::Mat DecodeFile(const fs::path& path, int flags, std::int64_t max_pixels) {
  const std::vector<std::uint8_t> bytes = ReadFileToBytes(path);
  HOI_CHECK(!bytes.empty(), "{}: empty file, not an image", path.string());
  if (const auto size = HeaderImageSize(bytes)) {
    if (static_cast<std::int64_t>(size->width) * size->height > max_pixels) {
      TooManyPixels(path, size->width, size->height, max_pixels);
    }
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data())),
                           flags);
  } catch (const cv::Exception& e) {
    HOI_THROW("{}: cannot decode image: {}", path.string(), e.what());
  }
  if (decoded.empty()) HOI_THROW("{}: cannot decode image (unknown or corrupt format)", path.string());
  if (static_cast<std::int64_t>(decoded.cols) * decoded.rows > max_pixels) {
    TooManyPixels(path, decoded.cols, decoded.rows, max_pixels);
  }
  return decoded;
}

std::uint32_t Be16(const std::uint8_t* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t Be32(const std::uint8_t* p) { return (Be16(p) << 16) | Be16(p + 2); }
std::int32_t Le32(const std::uint8_t* p) {
  return static_cast<std::int32_t>(std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
                                   (std::uint32_t{p[3]} << 24));
}

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void EncodeAndWrite(const fs::path& path, const cv::Mat& image) {
  std::string ext = LowerExtension(path);
  if (ext == ".jpeg") ext = ".jpg";
  if (ext == ".tif") ext = ".tiff";
  HOI_CHECK(ext == ".png" || ext == ".jpg" || ext == ".bmp" || ext == ".tiff",
            "{}: unsupported image extension '{}' (use .png, .jpg, .bmp or .tiff)", path.string(),
            path.extension().string());
  std::vector<std::uint8_t> buffer;
  bool ok = false;
  try {
    ok = cv::imencode(ext, image, buffer);
  } catch (const cv::Exception& e) {
    HOI_THROW("{}: cannot encode image: {}", path.string(), e.what());
  }
  HOI_CHECK(ok && !buffer.empty(), "{}: cannot encode image", path.string());
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buffer.data()), buffer.size()));
}

void CheckMask(const cv::Mat& m, const char* what) {
  HOI_CHECK(!m.empty(), "{}: empty mask", what);
  HOI_CHECK(m.type() == CV_8UC1, "{}: mask must be CV_8UC1 (got type {})", what, m.type());
}

}  // namespace

std::optional<ImageSize> HeaderImageSize(std::span<const std::uint8_t> b) {
  const auto clamp = [](std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v, 1 << 30)); };
  // PNG: signature, then the IHDR chunk (length, "IHDR", width, height; big-endian).
  static const std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 24 && std::equal(kPng, kPng + 8, b.begin()) &&
      std::string_view(reinterpret_cast<const char*>(b.data() + 12), 4) == "IHDR") {
    return ImageSize{clamp(Be32(b.data() + 16)), clamp(Be32(b.data() + 20))};
  }
  // BMP: "BM", width and height (signed; negative height = top-down) at 18 and 22.
  if (b.size() >= 26 && b[0] == 'B' && b[1] == 'M') {
    const std::int64_t w = Le32(b.data() + 18), h = Le32(b.data() + 22);
    return ImageSize{clamp(std::abs(w)), clamp(std::abs(h))};
  }
  // JPEG: walk the marker segments to the first start-of-frame (SOF0–SOF15 but DHT, JPG, DAC).
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    std::size_t i = 2;
    while (i + 4 <= b.size()) {
      if (b[i] != 0xFF) return std::nullopt;
      const std::uint8_t marker = b[i + 1];
      if (marker == 0xFF) {  // fill byte
        ++i;
        continue;
      }
      if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length
        i += 2;
        continue;
      }
      const std::size_t length = Be16(b.data() + i + 2);
      if (length < 2) return std::nullopt;
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        if (i + 9 > b.size()) return std::nullopt;
        return ImageSize{clamp(Be16(b.data() + i + 7)), clamp(Be16(b.data() + i + 5))};
      }
      if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // end, or scan data before any frame
      i += 2 + length;
    }
  }
  return std::nullopt;
}

cv::Mat ReadRgb(const fs::path& path, std::int64_t max_pixels) {
  cv::Mat bgr = DecodeFile(path, cv::IMREAD_COLOR, max_pixels);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void WriteImage(const fs::path& path, const cv::Mat& image) {
  HOI_CHECK(!image.empty(), "{}: cannot write an empty image", path.string());
  if (image.type() == CV_8UC3) {
    cv::Mat bgr;
    cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
    EncodeAndWrite(path, bgr);
  } else if (image.type() == CV_8UC1) {
    EncodeAndWrite(path, image);
  } else {
    HOI_THROW("{}: WriteImage expects CV_8UC3 (RGB) or CV_8UC1 (grey), got type {}", path.string(), image.type());
  }
}

cv::Mat BinarizeMask(const cv::Mat& image) {
  HOI_CHECK(!image.empty(), "BinarizeMask: empty image");
  cv::Mat grey;
  if (image.type() == CV_8UC1) {
    grey = image;
  } else if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  } else if (image.type() == CV_8UC4) {
    cv::cvtColor(image, grey, cv::COLOR_RGBA2GRAY);
  } else {
    HOI_THROW("BinarizeMask: expected an 8-bit grey or colour image, got type {}", image.type());
  }
  cv::Mat mask;
  cv::threshold(grey, mask, 127, 255, cv::THRESH_BINARY);  // value > 127 → 255
  return mask;
}

cv::Mat ReadMask(const fs::path& path, std::int64_t max_pixels) {
  // IMREAD_GRAYSCALE converts colour files to grey; 16-bit files are reduced to 8 bits.
  cv::Mat grey = DecodeFile(path, cv::IMREAD_GRAYSCALE, max_pixels);
  return BinarizeMask(grey);
}

void CheckSameSize(const cv::Mat& m, int width, int height, const std::string& what) {
  if (m.cols != width || m.rows != height) {
    HOI_THROW("{}: size {}x{} does not match the image {}x{}", what, m.cols, m.rows, width, height);
  }
}

cv::Mat ReadMask(const fs::path& path, int width, int height, std::int64_t max_pixels) {
  cv::Mat mask = ReadMask(path, max_pixels);
  CheckSameSize(mask, width, height, path.string());
  return mask;
}

cv::Mat ReadDepth(const fs::path& path, DepthEncoding enc, std::int64_t max_pixels) {
  HOI_CHECK(enc.metres_per_unit > 0 && std::isfinite(enc.metres_per_unit),
            "{}: depth scale must be positive and finite (got {})", path.string(), enc.metres_per_unit);
  cv::Mat raw = DecodeFile(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE, max_pixels);
  HOI_CHECK(raw.type() == CV_16UC1, "{}: depth image must be 16-bit unsigned single channel, got OpenCV type {}",
            path.string(), raw.type());
  cv::Mat depth;
  raw.convertTo(depth, CV_32FC1, enc.metres_per_unit);
  return depth;
}

void WriteDepth(const fs::path& path, const cv::Mat& depth_m, DepthEncoding enc) {
  HOI_CHECK(!depth_m.empty(), "{}: cannot write an empty depth map", path.string());
  HOI_CHECK(depth_m.type() == CV_32FC1 || depth_m.type() == CV_64FC1,
            "{}: depth map must be CV_32FC1 or CV_64FC1 metres, got type {}", path.string(), depth_m.type());
  HOI_CHECK(enc.metres_per_unit > 0 && std::isfinite(enc.metres_per_unit),
            "{}: depth scale must be positive and finite (got {})", path.string(), enc.metres_per_unit);
  HOI_CHECK(LowerExtension(path) == ".png", "{}: depth maps are written as 16-bit PNG", path.string());
  cv::Mat d64;
  depth_m.convertTo(d64, CV_64FC1);
  const double max_m = 65535.0 * enc.metres_per_unit;
  cv::Mat raw(d64.size(), CV_16UC1);
  for (int r = 0; r < d64.rows; ++r) {
    const double* src = d64.ptr<double>(r);
    auto* dst = raw.ptr<std::uint16_t>(r);
    for (int c = 0; c < d64.cols; ++c) {
      const double v = src[c];
      HOI_CHECK(std::isfinite(v) && v >= 0, "{}: depth at pixel ({}, {}) is {} (must be finite, >= 0)", path.string(),
                c, r, v);
      HOI_CHECK(v <= max_m + 0.5 * enc.metres_per_unit,
                "{}: depth {} m at pixel ({}, {}) exceeds the encodable maximum {} m", path.string(), v, c, r, max_m);
      dst[c] = static_cast<std::uint16_t>(std::lround(v / enc.metres_per_unit));
    }
  }
  EncodeAndWrite(path, raw);
}

int CountForeground(const cv::Mat& mask) {
  CheckMask(mask, "CountForeground");
  int n = 0;
  for (int r = 0; r < mask.rows; ++r) {
    const std::uint8_t* p = mask.ptr<std::uint8_t>(r);
    for (int c = 0; c < mask.cols; ++c) n += p[c] > 127;
  }
  return n;
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b, double both_empty) {
  CheckMask(a, "MaskIoU (first mask)");
  CheckMask(b, "MaskIoU (second mask)");
  CheckSameSize(b, a.cols, a.rows, "MaskIoU (second mask)");
  long long inter = 0, uni = 0;
  for (int r = 0; r < a.rows; ++r) {
    const std::uint8_t* pa = a.ptr<std::uint8_t>(r);
    const std::uint8_t* pb = b.ptr<std::uint8_t>(r);
    for (int c = 0; c < a.cols; ++c) {
      const bool fa = pa[c] > 127, fb = pb[c] > 127;
      inter += fa && fb;
      uni += fa || fb;
    }
  }
  return uni == 0 ? both_empty : static_cast<double>(inter) / static_cast<double>(uni);
}

double Ssim(const cv::Mat& a, const cv::Mat& b) {
  HOI_CHECK(!a.empty() && !b.empty(), "Ssim: empty image");
  HOI_CHECK(a.size() == b.size() && a.channels() == b.channels(),
            "Ssim: images differ in size or channels ({}x{}x{} vs {}x{}x{})", a.cols, a.rows, a.channels(), b.cols,
            b.rows, b.channels());
  HOI_CHECK(a.depth() == CV_32F || a.depth() == CV_64F, "Ssim: expects float images in [0,1] (type {})", a.type());
  HOI_CHECK(b.depth() == CV_32F || b.depth() == CV_64F, "Ssim: expects float images in [0,1] (type {})", b.type());
  constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;
  const cv::Size window(11, 11);
  constexpr double kSigma = 1.5;
  std::vector<cv::Mat> ca, cb;
  cv::split(a, ca);
  cv::split(b, cb);
  double total = 0;
  for (std::size_t ch = 0; ch < ca.size(); ++ch) {
    cv::Mat x, y;
    ca[ch].convertTo(x, CV_64F);
    cb[ch].convertTo(y, CV_64F);
    // Gaussian-weighted local statistics; borders reflect (the "same" convolution of SSIM).
    cv::Mat mu_x, mu_y, xx, yy, xy;
    cv::GaussianBlur(x, mu_x, window, kSigma, kSigma, cv::BORDER_REFLECT);
    cv::GaussianBlur(y, mu_y, window, kSigma, kSigma, cv::BORDER_REFLECT);
    cv::GaussianBlur(x.mul(x), xx, window, kSigma, kSigma, cv::BORDER_REFLECT);
    cv::GaussianBlur(y.mul(y), yy, window, kSigma, kSigma, cv::BORDER_REFLECT);
    cv::GaussianBlur(x.mul(y), xy, window, kSigma, kSigma, cv::BORDER_REFLECT);
    cv::Mat mu_xx = mu_x.mul(mu_x), mu_yy = mu_y.mul(mu_y), mu_xy = mu_x.mul(mu_y);
    cv::Mat s_xx = xx - mu_xx, s_yy = yy - mu_yy, s_xy = xy - mu_xy;
    cv::Mat num = (2 * mu_xy + kC1).mul(2 * s_xy + kC2);
    cv::Mat den = (mu_xx + mu_yy + kC1).mul(s_xx + s_yy + kC2);
    cv::Mat ssim_map;
    cv::divide(num, den, ssim_map);
    total += cv::mean(ssim_map)[0];
  }
  return total / static_cast<double>(ca.size());
}

}  // namespace hoi::image
