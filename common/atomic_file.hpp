#pragma once
// Writing output files so that nothing already written is lost or half-overwritten: the content
// goes to a temporary file next to the target, which is renamed over the target only once it is
// complete and flushed. A failure leaves the previous file untouched.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

namespace dtmr {

// Calls `write` with a stream on a temporary file, then renames it to `path`. Throws InputError
// (naming the path and why) if the file cannot be written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// Convenience overload for content already in memory.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// Creates `dir` (and parents) if needed; throws InputError naming it if that is impossible or if it
// exists and is not a directory.
void EnsureDirectory(const std::filesystem::path& dir);

// Checks, before any work, that the output file `path` can be created: its directory exists and is
// writable, and `path` is not a directory. Throws InputError naming the path otherwise.
void CheckOutputFile(const std::filesystem::path& path);

// Checks, before any work, that `dir` is a writable directory or can be created (with its missing
// parents) by EnsureDirectory. Throws InputError naming it otherwise.
void CheckOutputDirectory(const std::filesystem::path& dir);

// Reads a whole file; throws InputError (file, "cannot read", "is a directory") if it cannot be
// read.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace dtmr
