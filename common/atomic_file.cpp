#include "common/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <system_error>

#include "common/input_error.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;

// The reason a file cannot be created at `path`, for messages (empty if none is apparent).
std::string WhyNot(const fs::path& path) {
  std::error_code ec;
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  if (fs::is_directory(path, ec)) return " (it is a directory)";
  if (!fs::exists(parent, ec)) return " (directory " + parent.string() + " does not exist)";
  if (!fs::is_directory(parent, ec)) return " (" + parent.string() + " is not a directory)";
  if (::access(parent.c_str(), W_OK) != 0)
    return " (directory " + parent.string() + " is not writable)";
  return "";
}

// The nearest ancestor of `path` that exists (`path` itself if it exists).
fs::path ExistingAncestor(fs::path path) {
  std::error_code ec;
  if (path.empty()) return ".";
  path = fs::absolute(path, ec);
  while (!fs::exists(path, ec) && path.has_relative_path()) path = path.parent_path();
  return path;
}

}  // namespace

void CheckOutputFile(const fs::path& path) {
  std::error_code ec;
  if (path.empty()) throw InputError("", 0, "", "empty output file name");
  const std::string why = WhyNot(path);
  if (!why.empty()) throw InputError(path.string(), 0, "", "cannot write file" + why);
}

void CheckOutputDirectory(const fs::path& dir) {
  std::error_code ec;
  if (dir.empty()) throw InputError("", 0, "", "empty output directory name");
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw InputError(dir.string(), 0, "", "exists and is not a directory");
    if (::access(dir.c_str(), W_OK) != 0)
      throw InputError(dir.string(), 0, "", "directory is not writable");
    return;
  }
  // It will be created with its missing parents: the nearest existing one must be a writable
  // directory.
  const fs::path ancestor = ExistingAncestor(dir);
  if (!fs::is_directory(ancestor, ec))
    throw InputError(dir.string(), 0, "",
                     "cannot create directory: " + ancestor.string() + " is not a directory");
  if (::access(ancestor.c_str(), W_OK) != 0)
    throw InputError(dir.string(), 0, "",
                     "cannot create directory: " + ancestor.string() + " is not writable");
}

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), 0, "", "cannot write file" + WhyNot(path));
    try {
      write(out);
    } catch (...) {
      out.close();
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw;
    }
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw InputError(path.string(), 0, "", "error while writing " + tmp.string());
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError(path.string(), 0, "",
                     "cannot move " + tmp.string() + " into place: " + ec.message());
  }
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << content; });
}

void EnsureDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw InputError(dir.string(), 0, "", "exists and is not a directory");
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), 0, "", "cannot create directory: " + ec.message());
}

std::string ReadFileToString(const std::filesystem::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(path.string(), 0, "", "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string(), 0, "",
                     fs::exists(path, ec) ? "cannot read file (permission denied?)"
                                          : "cannot read file (no such file)");
  }
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace dtmr
