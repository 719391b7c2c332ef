// The trusted base stays small and its own (issue 11, proofs/SOUNDNESS.md): every file that
// dtmr-check compiles, that is the sources of dtmr-check and of the libraries it links (from the
// build: DTMR_TRUSTED_SOURCES) and the project headers they include (#include "...", followed
// transitively), lies in proofs/ and has fewer than 700 code lines in all. A code line is one that
// is not blank and not only a comment.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

constexpr int kLimit = 700;

// Lines that are not blank and not only a comment (a // line, or inside or around a /* */ block).
int CodeLines(const std::string& text) {
  std::istringstream in(text);
  int code = 0;
  bool in_block = false;
  for (std::string line; std::getline(in, line);) {
    std::string rest = line.substr(std::min(line.find_first_not_of(" \t\r"), line.size()));
    while (!rest.empty()) {  // drop leading comments, keep the rest of the line
      if (in_block) {
        const auto end = rest.find("*/");
        in_block = end == std::string::npos;
        rest = in_block ? "" : rest.substr(end + 2);
      } else if (rest.rfind("/*", 0) == 0) {
        in_block = true;
        rest = rest.substr(2);
      } else if (rest.rfind("//", 0) == 0) {
        rest.clear();
      } else {
        break;
      }
      rest = rest.substr(std::min(rest.find_first_not_of(" \t\r"), rest.size()));
    }
    code += !rest.empty();
  }
  return code;
}

TEST(TrustedBase, CodeLinesCountsCodeOnly) {
  EXPECT_EQ(CodeLines("int a;\n\n  // a comment\n/* block\n still */\nint b;  // tail\n"), 2);
  EXPECT_EQ(CodeLines("/* a */ int c;\n\t\n"), 1);
}

TEST(TrustedBase, IsTheCheckersOwnFilesUnder700CodeLines) {
  std::vector<std::string> todo;
  std::stringstream sources(DTMR_TRUSTED_SOURCES);
  for (std::string s; std::getline(sources, s, ',');) todo.push_back(s);
  ASSERT_GE(todo.size(), 3u) << DTMR_TRUSTED_SOURCES;  // check_main, checker, sha256
  const std::regex include(R"(^\s*#\s*include\s*"([^"]+)\")");
  std::map<std::string, int> lines;  // code lines by path, relative to the source root
  while (!todo.empty()) {
    const std::string path = todo.back();
    todo.pop_back();
    if (lines.count(path)) continue;
    std::ifstream in(std::string(DTMR_SOURCE_DIR) + "/" + path, std::ios::binary);
    ASSERT_TRUE(in.is_open()) << "cannot read " << path;
    const std::string text(std::istreambuf_iterator<char>(in), {});
    lines[path] = CodeLines(text);
    std::istringstream text_lines(text);
    std::smatch m;
    for (std::string line; std::getline(text_lines, line);) {
      if (std::regex_search(line, m, include)) todo.push_back(m[1]);
    }
  }
  int total = 0;
  for (const auto& [path, n] : lines) {
    EXPECT_EQ(path.rfind("proofs/", 0), 0u) << path << " is in the trusted base but not proofs/'s";
    std::cout << "  " << path << ": " << n << " code lines\n";
    total += n;
  }
  std::cout << "trusted base: " << lines.size() << " files, " << total << " code lines\n";
  EXPECT_LT(total, kLimit) << "the trusted base grew to " << total << " code lines";
}

}  // namespace
