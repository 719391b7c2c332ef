#include "common/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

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

}  // namespace
}  // namespace dtmr
