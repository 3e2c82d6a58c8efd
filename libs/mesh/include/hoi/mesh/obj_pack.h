#pragma once
// A lossless, compact form of OBJ text for the store's blobs (issue 12: meshes kept as binary
// arrays). PackObjText turns the text into columns of integers that compress well; UnpackObjText
// gives back exactly the same bytes — the store keeps the SHA-256 of the original file and
// checks it after unpacking, so a kept mesh file is the file that was imported, byte for byte.
//
// The form ("obj-columns", version 1). The text is split at '\n' into lines. A line is packed
// when it is a keyword `v`, `vn`, `vt` or `f` followed by 1–31 numbers, each after exactly one
// space, each number written as -?D+(.D+)? with no superfluous leading zero (D a decimal digit,
// at most 18 digits in all, at most 30 after the point); any other line (comments, `usemtl`,
// `f 1/2/3 …`, "1e-05", CRLF endings, …) is kept as its text. A number is kept as the integer
// of its digits (its decimal point and a "-0" sign recorded apart), as the difference from the
// number in the same column of the previous line of the same keyword: neighbouring vertices
// differ little, so these are small. Layout, after the version byte 1: the line count, then
// per line a kind byte (0: text; 32·keyword + count, keyword 1 v, 2 vn, 3 vt, 4 f), then the
// text lines joined by '\n', then per number its format byte (bit 7 "-0", bits 0–4 the fraction
// digits + 1, or 0 without a point) and its difference (zigzag, LEB128). Section lengths are
// LEB128 varints.
//
// Files of every kind may be given: PackObjText returns nullopt when no line packs. The packed
// form is meant for a general compressor afterwards (the store deflates it): on the real sheep's
// meshes deflate(packed) is about two thirds of deflate(text) (docs/limits.md has the figures).

#include <optional>
#include <string>
#include <string_view>

namespace hoi::mesh {

// The packed form of `text`, or nullopt when no line of it packs (not OBJ-like text).
// UnpackObjText(*PackObjText(t)) == t for every t (tests and a fuzz target check it).
std::optional<std::string> PackObjText(std::string_view text);

// The text a PackObjText result came from. Throws hoi::Error naming `what` on bytes that are not
// a well-formed packed form (a damaged blob); never reads out of bounds. A text has one packed
// form: varints in more bytes than needed and a "-0" mark on another number are refused, so a
// changed byte gives an error or other text, never the same text from other bytes.
std::string UnpackObjText(std::string_view packed, std::string_view what);

}  // namespace hoi::mesh
