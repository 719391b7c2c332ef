#include "common/json.hpp"

#include <gtest/gtest.h>

#include <string>

#include "common/input_error.hpp"

namespace dtmr {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseJsonStrict(text, "f.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonTest, ParsesValidDocuments) {
  const auto j = ParseJsonStrict(R"({"a": 1, "b": [{"a": 2}, {"a": 3}], "c": {"a": 4}})", "f.json");
  EXPECT_EQ(j["a"], 1);
  EXPECT_EQ(j["b"][1]["a"], 3);
  // Equal keys in different objects are fine.
  EXPECT_EQ(j["c"]["a"], 4);
}

TEST(JsonTest, RefusesADuplicateKeyWithItsPath) {
  EXPECT_EQ(ErrorOf(R"({"dt": 1, "dt": 2})"),
            "f.json: key 'dt': duplicate key (each key may occur once per object)");
  EXPECT_EQ(ErrorOf(R"({"pairs": [{"x": 1}, {"x": 1, "y": [1, {"z": 0, "z": 1}]}]})"),
            "f.json: key 'pairs[1].y[1].z': duplicate key (each key may occur once per object)");
  EXPECT_EQ(ErrorOf(R"({"a": {"b": 1}, "c": [[], {"d": 1, "d": 1}]})"),
            "f.json: key 'c[1].d': duplicate key (each key may occur once per object)");
}

TEST(JsonTest, EveryParserErrorIsAnInputErrorNamingTheFile) {
  // 1e400 is json::out_of_range, not json::parse_error.
  EXPECT_NE(ErrorOf(R"({"threshold": 1e400})").find("f.json: not valid JSON"), std::string::npos);
  const std::string syntax = ErrorOf("{\n\"a\": 1,\n}");
  EXPECT_NE(syntax.find("f.json:3: not valid JSON"), std::string::npos) << syntax;
  EXPECT_NE(ErrorOf("").find("f.json"), std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2").find("f.json"), std::string::npos);
  EXPECT_NE(ErrorOf("\"\\ud800\"").find("f.json"), std::string::npos);        // lone surrogate
  EXPECT_NE(ErrorOf("{\"a\": \"\xff\"}").find("f.json"), std::string::npos);  // invalid UTF-8
}

TEST(JsonTest, ReadJsonFileNamesAMissingFile) {
  try {
    ReadJsonFile("/nonexistent/x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/x.json");
  }
}

}  // namespace
}  // namespace dtmr
