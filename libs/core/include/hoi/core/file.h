#pragma once
// File utilities: whole-file reads that name the file in their errors, and atomic writes
// (temporary file in the same folder, fsync, rename) so a crash never leaves half a file.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace hoi {

// Reads the whole file; throws hoi::Error naming the path when it is missing or unreadable.
std::string ReadFileToString(const std::filesystem::path& path);
std::vector<std::uint8_t> ReadFileToBytes(const std::filesystem::path& path);

// Writes `data` to `path` atomically (creating parent folders). Throws hoi::Error on failure;
// on failure the previous content of `path`, if any, is untouched.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view data);

struct AtomicWriteOptions {
  // fsync the file before the rename. Without it the write is still atomic for readers and a
  // killed process (temporary name, then rename), but not durable across a power loss until
  // the caller syncs: batches write many files this way and SyncFolder() once at the end.
  bool sync = true;
};
void WriteFileAtomic(const std::filesystem::path& path, std::string_view data, const AtomicWriteOptions& options);

// fsyncs a folder (its entries: the renames into it). Throws hoi::Error naming the folder.
void SyncFolder(const std::filesystem::path& folder);

// Deepest nesting of arrays and objects accepted in JSON that hoikit reads (hoikit's own files
// nest at most 8 levels). Deeper input is refused before parsing.
inline constexpr int kMaxJsonDepth = 64;

// Nesting depth of arrays/objects in JSON text (brackets inside strings do not count); stops
// scanning once the depth exceeds `stop_above` and returns that depth. No allocation.
int JsonNestingDepth(std::string_view text, int stop_above = kMaxJsonDepth);

// Parses JSON text; throws hoi::Error "<what>: malformed JSON: …" or "<what>: JSON nested
// deeper than <max_depth> levels" (checked first, so hostile nesting costs no memory).
nlohmann::json ParseJson(std::string_view text, const std::string& what, int max_depth = kMaxJsonDepth);

// Parses a JSON file (ParseJson); errors name the file and the parser's position.
nlohmann::json ReadJsonFile(const std::filesystem::path& path, int max_depth = kMaxJsonDepth);

// Throws hoi::Error "<path>: file of N MB is over the limit of M MB (<option>)" when the file
// is larger than max_bytes; `option` names how the limit is raised (e.g. "--max-file-mb").
void CheckFileSize(const std::filesystem::path& path, std::uintmax_t max_bytes, const std::string& option);

// Writes JSON (indented by `indent`, -1 for compact) atomically with a trailing newline.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value, int indent = 2);

// Path of `path` relative to `root` in generic ('/') form; throws when it is not under root.
std::string RelativePath(const std::filesystem::path& path, const std::filesystem::path& root);

}  // namespace hoi
