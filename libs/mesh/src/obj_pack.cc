// The "obj-columns" form of OBJ text (obj_pack.h).
#include "hoi/mesh/obj_pack.h"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <vector>

#include "hoi/core/error.h"

namespace hoi::mesh {
namespace {

constexpr std::uint8_t kVersion = 1;
constexpr int kMaxNumbers = 31;         // per line (5 bits of the kind byte)
constexpr int kMaxDigits = 18;          // in all: the integer fits in int64 with room for differences
constexpr int kMaxDecimalFirst = 9;     // up to this many digits a number is kept as its digits first
constexpr std::uint8_t kDouble = 0x20;  // format byte of a number kept as its IEEE double
constexpr int kMaxFractionDigits = 30;  // 5 bits of the format byte, less one
constexpr std::array<std::string_view, 5> kKeywords = {"", "v", "vn", "vt", "f"};

void PutVarint(std::uint64_t x, std::string& out) {
  while (x >= 0x80) {
    out.push_back(static_cast<char>((x & 0x7f) | 0x80));
    x >>= 7;
  }
  out.push_back(static_cast<char>(x));
}

std::uint64_t ZigZag(std::int64_t x) {
  return (static_cast<std::uint64_t>(x) << 1) ^ static_cast<std::uint64_t>(x >> 63);
}
std::int64_t UnZigZag(std::uint64_t x) { return static_cast<std::int64_t>(x >> 1) ^ -static_cast<std::int64_t>(x & 1); }

struct Number {
  std::int64_t value = 0;   // the digits as one integer, with the sign
  std::uint8_t format = 0;  // bit 7: "-0"; bits 0–4: fraction digits + 1, 0 without a point;
                            // kDouble: the number is `d`, written as fmt's shortest round trip
  double d = 0;
  int digits = 0;  // of the decimal form
};

// One token as -?D+(.D+)? with no superfluous leading zero; false otherwise.
bool ParseDecimal(std::string_view t, Number* n) {
  std::size_t i = 0;
  const bool negative = !t.empty() && t[0] == '-';
  if (negative) ++i;
  const std::size_t int_start = i;
  while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
  const std::size_t int_digits = i - int_start;
  if (int_digits == 0 || (int_digits > 1 && t[int_start] == '0')) return false;
  std::size_t frac_digits = 0;
  bool point = false;
  if (i < t.size() && t[i] == '.') {
    point = true;
    const std::size_t frac_start = ++i;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
    frac_digits = i - frac_start;
    if (frac_digits == 0) return false;
  }
  if (i != t.size() || int_digits + frac_digits > kMaxDigits || frac_digits > kMaxFractionDigits) return false;
  std::int64_t v = 0;
  for (const char c : t.substr(int_start)) {
    if (c != '.') v = v * 10 + (c - '0');
  }
  n->value = negative ? -v : v;
  n->format = static_cast<std::uint8_t>((point ? frac_digits + 1 : 0) | (negative && v == 0 ? 0x80 : 0));
  n->digits = static_cast<int>(int_digits + frac_digits);
  return true;
}

// A token kept as a double: the text fmt's "{}" gives for it (the shortest that reads back as
// the same double, hoikit's own OBJ writer) is the token itself.
bool ParseDouble(std::string_view t, Number* n) {
  double d = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
  if (ec != std::errc() || end != t.data() + t.size()) return false;
  if (fmt::format("{}", d) != t) return false;
  n->d = d;
  n->format = kDouble;
  return true;
}

// A token's packed number: its digits when it has at most kMaxDecimalFirst (small differences
// between neighbours), else its double when that gives it back (17 digits of noise deflate
// better as IEEE bytes), else its digits (up to kMaxDigits); false when none fits.
bool ParseNumber(std::string_view t, Number* n) {
  const bool decimal = ParseDecimal(t, n);
  if (decimal && n->digits <= kMaxDecimalFirst) return true;
  Number as_double;
  if (ParseDouble(t, &as_double)) {
    *n = as_double;
    return true;
  }
  return decimal;
}

void AppendNumber(const Number& n, std::string& out) {
  const bool negative = n.value < 0 || (n.format & 0x80);
  const int frac = (n.format & 0x1f) == 0 ? 0 : (n.format & 0x1f) - 1;
  std::string digits = std::to_string(n.value < 0 ? -static_cast<std::uint64_t>(n.value) : n.value);
  if (static_cast<int>(digits.size()) <= frac) digits.insert(0, frac + 1 - digits.size(), '0');
  if (negative) out.push_back('-');
  if ((n.format & 0x1f) == 0) {
    out += digits;
  } else {
    out.append(digits, 0, digits.size() - frac);
    out.push_back('.');
    out.append(digits, digits.size() - frac, frac);
  }
}

// A line's kind byte and numbers; kind 0 when it does not pack.
std::uint8_t PackLine(std::string_view line, std::vector<Number>* numbers) {
  numbers->clear();
  const std::size_t sp = line.find(' ');
  if (sp == std::string_view::npos) return 0;
  int keyword = 0;
  for (int k = 1; k < static_cast<int>(kKeywords.size()); ++k) {
    if (line.substr(0, sp) == kKeywords[k]) keyword = k;
  }
  if (keyword == 0) return 0;
  std::size_t at = sp + 1;
  while (true) {
    const std::size_t end = std::min(line.find(' ', at), line.size());
    Number n;
    if (!ParseNumber(line.substr(at, end - at), &n) || numbers->size() == kMaxNumbers) return 0;
    numbers->push_back(n);
    if (end == line.size()) break;
    at = end + 1;
  }
  return static_cast<std::uint8_t>(32 * keyword + numbers->size());
}

class Reader {
 public:
  Reader(std::string_view bytes, std::string_view what) : bytes_(bytes), what_(what) {}
  std::uint8_t Byte() {
    if (at_ >= bytes_.size()) Fail("ends early");
    return static_cast<std::uint8_t>(bytes_[at_++]);
  }
  std::uint64_t Varint() {
    std::uint64_t x = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const std::uint8_t b = Byte();
      x |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) {
        if (b == 0 && shift > 0) Fail("holds a number in more bytes than it needs");
        return x;
      }
    }
    Fail("holds a number of more than 64 bits");
  }
  std::string_view Take(std::uint64_t n) {
    if (n > bytes_.size() - at_) Fail("ends early");
    const std::string_view out = bytes_.substr(at_, n);
    at_ += n;
    return out;
  }
  std::size_t left() const { return bytes_.size() - at_; }
  [[noreturn]] void Fail(std::string_view why) const {
    HOI_THROW("{}: packed OBJ text {} (at byte {} of {}); the blob is damaged", what_, why, at_, bytes_.size());
  }

 private:
  std::string_view bytes_;
  std::string_view what_;
  std::size_t at_ = 0;
};

}  // namespace

std::optional<std::string> PackObjText(std::string_view text) {
  std::string kinds, lines, formats, values;
  std::vector<std::uint64_t> doubles;
  std::array<std::array<std::int64_t, kMaxNumbers>, kKeywords.size()> previous{};
  std::vector<Number> numbers;
  std::uint64_t line_count = 0, packed = 0, text_lines = 0;
  std::size_t at = 0;
  while (true) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, end - at);
    const std::uint8_t kind = PackLine(line, &numbers);
    kinds.push_back(static_cast<char>(kind));
    ++line_count;
    if (kind == 0) {
      if (text_lines++) lines.push_back('\n');
      lines += line;
    } else {
      ++packed;
      auto& prev = previous[kind / 32];
      for (std::size_t j = 0; j < numbers.size(); ++j) {
        formats.push_back(static_cast<char>(numbers[j].format));
        if (numbers[j].format == kDouble) {
          std::uint64_t bits = 0;
          std::memcpy(&bits, &numbers[j].d, sizeof bits);
          doubles.push_back(bits);
          continue;
        }
        PutVarint(ZigZag(numbers[j].value - prev[j]), values);
        prev[j] = numbers[j].value;
      }
    }
    if (end == text.size()) break;
    at = end + 1;
  }
  if (packed == 0) return std::nullopt;
  std::string out;
  out.push_back(static_cast<char>(kVersion));
  PutVarint(line_count, out);
  out += kinds;
  PutVarint(lines.size(), out);
  out += lines;
  PutVarint(formats.size(), out);
  out += formats;
  // The doubles byte by byte: every first byte, then every second, … (the sign and exponent
  // bytes of neighbouring coordinates repeat, so the planes deflate well).
  PutVarint(doubles.size(), out);
  for (int k = 0; k < 8; ++k) {
    for (const std::uint64_t bits : doubles) out.push_back(static_cast<char>(bits >> (8 * k)));
  }
  out += values;
  return out;
}

std::string UnpackObjText(std::string_view packed, std::string_view what) {
  Reader r(packed, what);
  if (const std::uint8_t v = r.Byte(); v != kVersion) r.Fail(fmt::format("has version {}, not {}", v, kVersion));
  const std::uint64_t line_count = r.Varint();
  if (line_count == 0 || line_count > r.left()) r.Fail("has an impossible line count");
  const std::string_view kinds = r.Take(line_count);
  const std::string_view lines = r.Take(r.Varint());
  const std::uint64_t format_count = r.Varint();
  const std::string_view formats = r.Take(format_count);
  const std::uint64_t double_count = r.Varint();
  if (double_count > r.left() / 8) r.Fail("has an impossible count of doubles");
  const std::string_view planes = r.Take(8 * double_count);
  std::size_t double_at = 0;
  std::array<std::array<std::int64_t, kMaxNumbers>, kKeywords.size()> previous{};
  std::string out;
  std::size_t text_at = 0, format_at = 0;
  bool first_text = true;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    if (i) out.push_back('\n');
    const auto kind = static_cast<std::uint8_t>(kinds[i]);
    if (kind == 0) {
      if (!first_text) {
        if (text_at >= lines.size() || lines[text_at] != '\n') r.Fail("has fewer text lines than its kinds name");
        ++text_at;
      }
      first_text = false;
      const std::size_t end = std::min(lines.find('\n', text_at), lines.size());
      out.append(lines, text_at, end - text_at);
      text_at = end;
      continue;
    }
    const std::size_t keyword = kind / 32, count = kind % 32;
    if (keyword == 0 || keyword >= kKeywords.size() || count == 0) r.Fail(fmt::format("has a bad line kind {}", kind));
    out += kKeywords[keyword];
    auto& prev = previous[keyword];
    for (std::size_t j = 0; j < count; ++j) {
      if (format_at >= formats.size()) r.Fail("has fewer numbers than its lines name");
      Number n;
      n.format = static_cast<std::uint8_t>(formats[format_at++]);
      out.push_back(' ');
      if (n.format == kDouble) {
        if (double_at >= double_count) r.Fail("has fewer doubles than its numbers name");
        std::uint64_t bits = 0;
        for (int k = 0; k < 8; ++k) {
          bits |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(planes[k * double_count + double_at]))
                  << (8 * k);
        }
        ++double_at;
        double d = 0;
        std::memcpy(&d, &bits, sizeof d);
        const std::string text = fmt::format("{}", d);
        if (Number decimal; ParseDecimal(text, &decimal) && decimal.digits <= kMaxDecimalFirst)
          r.Fail("keeps as a double a number it keeps as digits");  // one packed form per text
        out += text;
        continue;
      }
      if ((n.format & 0x60) || (n.format & 0x1f) > kMaxFractionDigits + 1) r.Fail("has a bad number format");
      const std::int64_t delta = UnZigZag(r.Varint());
      if (__builtin_add_overflow(prev[j], delta, &n.value) || n.value == INT64_MIN) r.Fail("has a number out of range");
      if ((n.format & 0x80) && n.value != 0) r.Fail("marks a number other than 0 as -0");
      prev[j] = n.value;
      const std::size_t start = out.size();
      AppendNumber(n, out);
      if (out.size() - start > kMaxDecimalFirst + 1) {  // long: would it have been kept as a double?
        const std::string_view text(out.data() + start, out.size() - start);
        if (Number as_double;
            ParseDecimal(text, &as_double) && as_double.digits > kMaxDecimalFirst && ParseDouble(text, &as_double))
          r.Fail("keeps as digits a number it keeps as a double");  // one packed form per text
      }
    }
  }
  if (text_at != lines.size() || format_at != formats.size() || double_at != double_count || r.left() != 0)
    r.Fail("has bytes left over");
  return out;
}

}  // namespace hoi::mesh
