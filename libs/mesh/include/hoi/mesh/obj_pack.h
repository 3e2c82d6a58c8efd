#pragma once
// A lossless, compact form of OBJ text for the store's blobs (issue 12: meshes kept as binary
// arrays). PackObjText turns the text into columns of integers that compress well; UnpackObjText
// gives back exactly the same bytes — the store keeps the SHA-256 of the original file and
// checks it after unpacking, so a kept mesh file is the file that was imported, byte for byte.
//
// The form ("obj-columns", version 1). The text is split at '\n' into lines. A line is packed
// when it is a keyword `v`, `vn`, `vt` or `f` followed by 1–31 numbers, each after exactly one
// space; any other line (comments, `usemtl`, `f 1/2/3 …`, CRLF endings, …) is kept as its text.
// A number is kept one of two ways, or its line is kept as text:
//  - as its digits: -?D+(.D+)? with no superfluous leading zero and at most 18 digits (30 after
//    the point), kept as the integer of its digits (the point and a "-0" sign recorded apart),
//    as the difference from the number in the same column of the previous line of the same
//    keyword: neighbouring vertices differ little (Open3D's 6 significant digits);
//  - as an IEEE double, when it has more than 9 digits (or an exponent) and is exactly what
//    fmt's "{}" writes for that double (the shortest round trip: hoikit's own OBJ writer).
// Layout, after the version byte 1: the line count, per line a kind byte (0: text; 32·keyword +
// count, keyword 1 v, 2 vn, 3 vt, 4 f), the text lines joined by '\n', per number its format
// byte (0x20: a double; else bit 7 "-0", bits 0–4 the fraction digits + 1, or 0 without a
// point), the doubles as 8 byte planes (every value's byte 0, then byte 1, …), then the digits'
// differences (zigzag, LEB128). Counts and lengths are LEB128 varints.
//
// Files of every kind may be given: PackObjText returns nullopt when no line packs. The packed
// form is meant for a general compressor afterwards (the store deflates it): deflate(packed) is
// about two thirds of deflate(text) on the real sheep's meshes and on hoikit's own.

#include <optional>
#include <string>
#include <string_view>

namespace hoi::mesh {

// The packed form of `text`, or nullopt when no line of it packs (not OBJ-like text).
// UnpackObjText(*PackObjText(t)) == t for every t (tests and a fuzz target check it).
std::optional<std::string> PackObjText(std::string_view text);

// The text a PackObjText result came from. Throws hoi::Error naming `what` on bytes that are not
// a well-formed packed form (a damaged blob); never reads out of bounds. A text has one packed
// form: varints in more bytes than needed, a "-0" mark on another number and a number kept the
// other way than PackObjText keeps it are refused, so a changed byte gives an error or other
// text, never the same text from other bytes.
std::string UnpackObjText(std::string_view packed, std::string_view what);

}  // namespace hoi::mesh
