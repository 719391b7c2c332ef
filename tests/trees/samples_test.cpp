#include "trees/samples.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "common/input_error.hpp"

namespace dtmr::trees {
namespace {

std::string ErrorOf(const std::string& text, const SampleReadOptions& o = {}) {
  try {
    ParseSamples(text, "s.csv", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SamplesTest, ParsesAndCodesNamesInSortedOrder) {
  const SampleSet s =
      ParseSamples("dx,dy,dtheta,controller,failure\n0.5,-1,0.25,b,y\n1e-3,2,-3,a,x\n", "s.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.controller_names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(s.label_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(s.controller[0], 1);
  EXPECT_EQ(s.label[1], 0);
  EXPECT_EQ(s.x[1][0], 1e-3);
  EXPECT_EQ(s.line[1], 3);
}

TEST(SamplesTest, BadInputNamesFileLineAndColumn) {
  const std::string h = "dx,dy,dtheta,controller,failure\n";
  EXPECT_NE(ErrorOf("dx,dy,controller,failure\n1,2,a,x\n").find("dtheta"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,2,0,a,x\n1,zz,0,a,x\n").find("s.csv:3"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,nan,0,a,x\n").find("s.csv:2"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,inf,0,a,x\n").find("not a finite"), std::string::npos);
  EXPECT_NE(ErrorOf(h).find("no data rows"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("s.csv"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,2,3.5,a,x\n").find("(-pi, pi]"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,2,0,,x\n").find("empty controller"), std::string::npos);
  EXPECT_NE(ErrorOf(h + "1,2,0,a;b,x\n").find("s.csv:2"), std::string::npos);
  SampleReadOptions known;
  known.controller_names = {"a"};
  EXPECT_NE(ErrorOf(h + "1,2,0,a,x\n1,2,0,q,x\n", known)
                .find("s.csv:3: key 'controller': "
                      "unknown controller 'q'"),
            std::string::npos);
  known.require_label = false;
  EXPECT_EQ(ErrorOf("dx,dy,dtheta,controller\n1,2,0,a\n", known), "");
}

TEST(SamplesTest, AngleConvention) {
  EXPECT_EQ(WrapAngle(std::numbers::pi), std::numbers::pi);
  EXPECT_EQ(WrapAngle(-std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(WrapAngle(3 * std::numbers::pi / 2), -std::numbers::pi / 2, 1e-15);
  const std::string h = "dx,dy,dtheta,controller,failure\n";
  EXPECT_NE(ErrorOf(h + "0,0,-3.141592653589793,a,x\n"), "");  // -pi is outside (-pi, pi]
  EXPECT_EQ(ErrorOf(h + "0,0,3.141592653589793,a,x\n"), "");
}

}  // namespace
}  // namespace dtmr::trees
