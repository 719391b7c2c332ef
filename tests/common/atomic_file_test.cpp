#include "common/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "common/input_error.hpp"

namespace dtmr {
namespace {

TEST(AtomicFileTest, FailedWriteLeavesThePreviousFileIntact) {
  const auto dir = std::filesystem::temp_directory_path() / "dtmr_atomic_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "out.txt";
  WriteFileAtomically(path, "first\n");
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](std::ostream& out) {
                                     out << "half";
                                     throw std::runtime_error("boom");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadFileToString(path), "first\n");
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  WriteFileAtomically(path, "second\n");
  EXPECT_EQ(ReadFileToString(path), "second\n");
  std::filesystem::remove_all(dir);
}

// Every failure to write is an InputError naming the path (exit 2 in the CLI), not a bare
// std::runtime_error (which the CLI reported as an internal error, exit 3).
TEST(AtomicFileTest, AFileThatCannotBeWrittenIsAnInputError) {
  try {
    WriteFileAtomically("/nonexistent_dir/bounds.json", "x");
    FAIL() << "written";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent_dir/bounds.json");
    EXPECT_NE(e.reason().find("/nonexistent_dir does not exist"), std::string::npos) << e.what();
  }
  const auto dir = std::filesystem::temp_directory_path() / "dtmr_atomic_dir_test";
  std::filesystem::create_directories(dir);
  EXPECT_THROW(WriteFileAtomically(dir, "x"), InputError);  // a directory is not a file
  std::filesystem::remove_all(dir);
}

TEST(AtomicFileTest, OutputsAreCheckedBeforeAnyWork) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / "dtmr_check_output_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A file in an existing directory, or a directory whose parents can be created: fine.
  EXPECT_NO_THROW(CheckOutputFile(dir / "bounds.json"));
  EXPECT_NO_THROW(CheckOutputDirectory(dir / "a" / "b"));
  EXPECT_NO_THROW(CheckOutputDirectory(dir));
  EXPECT_FALSE(fs::exists(dir / "a"));  // checking creates nothing
  // A missing parent of a file, a file where a directory should be, a directory as a file.
  EXPECT_THROW(CheckOutputFile(dir / "missing" / "bounds.json"), InputError);
  WriteFileAtomically(dir / "plain", "x");
  EXPECT_THROW(CheckOutputDirectory(dir / "plain"), InputError);
  EXPECT_THROW(CheckOutputDirectory(dir / "plain" / "sub"), InputError);
  EXPECT_THROW(CheckOutputFile(dir), InputError);
  fs::remove_all(dir);
}

TEST(AtomicFileTest, ReadingADirectorySaysItIsADirectory) {
  try {
    ReadFileToString(std::filesystem::temp_directory_path());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.reason().find("is a directory"), std::string::npos) << e.what();
  }
  try {
    ReadFileToString("/nonexistent.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.reason().find("no such file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dtmr
