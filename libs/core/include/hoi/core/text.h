#pragma once
// Text that came from outside (file and folder names, file content quoted in messages):
// checks for valid UTF-8 and a printable form that is always valid UTF-8.

#include <string>
#include <string_view>

namespace hoi {

// True when `text` is well-formed UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool IsValidUtf8(std::string_view text);

// True when `text` is valid UTF-8 without control characters (U+0000–U+001F, U+007F–U+009F):
// what hoikit accepts as a sample, category or file name.
bool IsCleanName(std::string_view text);

// `text` with every byte that is not part of valid UTF-8, and every control character, written
// as \xNN (a backslash itself stays as it is): valid UTF-8 that shows the bytes, for messages
// and JSON reports.
std::string EscapeBytes(std::string_view text);

}  // namespace hoi
