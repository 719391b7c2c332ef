#pragma once
// Writing output files so that nothing already written is lost or half-overwritten: the content
// goes to a temporary file next to the target, which is renamed over the target only once it is
// complete and flushed. A failure leaves the previous file untouched.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

namespace dtmr {

// Calls `write` with a stream on a temporary file, then renames it to `path`. Throws
// std::runtime_error (naming the path) if the file cannot be written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// Convenience overload for content already in memory.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// Creates `dir` (and parents) if needed; throws InputError naming it if that is impossible or if it
// exists and is not a directory.
void EnsureDirectory(const std::filesystem::path& dir);

// Reads a whole file; throws InputError (file, "cannot read") if it cannot be opened.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace dtmr
