// The `dtmr tree` commands end to end: outputs, and bad input -> exit code 2 with file and line.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/csv.hpp"

namespace {

const std::string kDtmr = std::string(DTMR_BINARY_DIR) + "/cli/dtmr";

struct RunResult {
  int code;
  std::string output;  // stdout and stderr
};

RunResult Dtmr(const std::string& args) {
  const std::string cmd = kDtmr + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class TreeCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("dtmr_tree_cmd_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    std::ofstream f(Path("train.csv"));
    f << "dx,dy,dtheta,controller,failure\n";
    for (int i = 0; i < 60; ++i)
      f << (i % 10) * 0.1 << "," << (i % 7) * 0.2 - 0.5 << "," << ((i % 5) - 2) * 0.5 << ","
        << (i % 2 ? "mpc_a" : "mpc_b") << "," << ((i % 10) < 5 ? "nominal" : "motor") << "\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  void Write(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name)) << text;
  }
  std::filesystem::path dir_;
};

TEST_F(TreeCommandTest, FitPredictMarginKnn) {
  ASSERT_EQ(Dtmr("tree fit --samples " + Path("train.csv") + " --out " + Path("tree.json") +
                 " --max-depth 4 --criterion entropy")
                .code,
            0);
  RunResult r = Dtmr("tree predict --tree " + Path("tree.json") + " --samples " +
                     Path("train.csv") + " --out " + Path("pred.csv"));
  ASSERT_EQ(r.code, 0) << r.output;
  const dtmr::CsvTable pred = dtmr::CsvTable::Read(Path("pred.csv"));
  ASSERT_EQ(pred.rows(), 60u);
  EXPECT_EQ(pred.Cell(0, pred.Column("label")), "nominal");
  EXPECT_EQ(pred.Cell(0, pred.Column("explanation")), "dx <= 0.45");
  EXPECT_EQ(pred.Cell(9, pred.Column("label")), "motor");
  // A tree whose explanation holds a controller subset still writes one cell per column.
  Write("subset.csv",
        "dx,dy,dtheta,controller,failure\n0,0,0,a,p\n0,0,0,b,q\n0,0,0,c,p\n0,0,0,d,q\n");
  ASSERT_EQ(Dtmr("tree fit --samples " + Path("subset.csv") + " --out " + Path("subset.json")).code,
            0);
  r = Dtmr("tree predict --tree " + Path("subset.json") + " --samples " + Path("subset.csv") +
           " --out " + Path("subset_pred.csv"));
  ASSERT_EQ(r.code, 0) << r.output;
  const dtmr::CsvTable sp = dtmr::CsvTable::Read(Path("subset_pred.csv"));
  EXPECT_EQ(sp.Cell(0, sp.Column("explanation")), "controller in {a; c}");
  r = Dtmr("tree margin --tree " + Path("tree.json") + " --samples " + Path("train.csv") +
           " --metric linf --weights 1,1,1 --radius 0.2 --out " + Path("margin.csv"));
  ASSERT_EQ(r.code, 0) << r.output;
  const dtmr::CsvTable margin = dtmr::CsvTable::Read(Path("margin.csv"));
  EXPECT_EQ(margin.Cell(0, margin.Column("distance")), "0.45");  // dx = 0 to the face 0.45
  EXPECT_EQ(margin.Cell(0, margin.Column("nearest_other_label")), "motor");
  EXPECT_EQ(margin.Cell(0, margin.Column("labels_within_radius")), "nominal");
  EXPECT_EQ(margin.Cell(4, margin.Column("labels_within_radius")), "motor;nominal");  // dx 0.4
}

// The paper's kNN scheme from the command line, on data whose answer is known by hand: with
// N_s = 2 every sample's delta is the distance 1 to its neighbour; a query next to (0, 0, 0) has
// delta* = 1 and sees only "nominal"; a query half-way between the groups is 4.5 from the nearest
// sample of each, so the radius is 4.5 and both labels count (the radius is inclusive).
TEST_F(TreeCommandTest, KnnReportsDeltaPlausibleSetAndRadius) {
  Write("knn_train.csv",
        "dx,dy,dtheta,controller,failure\n0,0,0,a,nominal\n1,0,0,a,nominal\n"
        "10,0,0,a,motor\n11,0,0,a,motor\n");
  Write("knn_queries.csv", "dx,dy,dtheta,controller\n0.25,0,0,a\n5.5,0,0,a\n10.5,0,0,a\n");
  for (const std::string metric : {"l2", "linf"}) {
    const RunResult r = Dtmr("tree knn --samples " + Path("knn_train.csv") + " --queries " +
                             Path("knn_queries.csv") + " --neighbors 2 --metric " + metric +
                             " --weights 1,1,1 --out " + Path("knn.csv"));
    ASSERT_EQ(r.code, 0) << r.output;
    const dtmr::CsvTable knn = dtmr::CsvTable::Read(Path("knn.csv"));
    ASSERT_EQ(knn.rows(), 3u);
    ASSERT_EQ(knn.header(), (std::vector<std::string>{"delta", "plausible", "radius"}));
    EXPECT_EQ(knn.Cell(0, 0), "1") << metric;
    EXPECT_EQ(knn.Cell(0, 1), "nominal") << metric;
    EXPECT_EQ(knn.Cell(0, 2), "1") << metric;
    EXPECT_EQ(knn.Cell(1, 0), "1") << metric;
    EXPECT_EQ(knn.Cell(1, 1), "motor;nominal") << metric;
    EXPECT_EQ(knn.Cell(1, 2), "4.5") << metric;
    EXPECT_EQ(knn.Cell(2, 1), "motor") << metric;
  }
  // Without --out, the same table on stdout.
  const RunResult r = Dtmr("tree knn --samples " + Path("knn_train.csv") + " --queries " +
                           Path("knn_queries.csv") + " --neighbors 2 --weights 1,1,1");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, "delta,plausible,radius\n1,nominal,1\n1,motor;nominal,4.5\n1,motor,1\n");
}

TEST_F(TreeCommandTest, BadInputExitsWithCode2AndNamesFileAndLine) {
  ASSERT_EQ(Dtmr("tree fit --samples " + Path("train.csv") + " --out " + Path("tree.json")).code,
            0);
  Write("missing.csv", "dx,dy,controller,failure\n1,2,mpc_a,x\n");
  RunResult r = Dtmr("tree fit --samples " + Path("missing.csv") + " --out " + Path("t2.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("dtheta"), std::string::npos) << r.output;
  Write("nan.csv", "dx,dy,dtheta,controller\n0,0,0,mpc_a\n0,nan,0,mpc_a\n");
  r = Dtmr("tree predict --tree " + Path("tree.json") + " --samples " + Path("nan.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nan.csv:3"), std::string::npos) << r.output;
  Write("unknown.csv", "dx,dy,dtheta,controller\n0,0,0,mpc_z\n");
  r = Dtmr("tree margin --tree " + Path("tree.json") + " --samples " + Path("unknown.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown.csv:2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unknown controller 'mpc_z'"), std::string::npos) << r.output;
  Write("empty.csv", "");
  r = Dtmr("tree fit --samples " + Path("empty.csv") + " --out " + Path("t3.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("empty.csv"), std::string::npos) << r.output;
  Write("bad_tree.json", "{\"format\": \"dtmr-tree\"}");
  r = Dtmr("tree predict --tree " + Path("bad_tree.json") + " --samples " + Path("train.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("bad_tree.json"), std::string::npos) << r.output;
  r = Dtmr("tree knn --samples " + Path("train.csv") + " --queries " + Path("unknown.csv") +
           " --neighbors 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown.csv:2"), std::string::npos) << r.output;
  r = Dtmr("tree knn --samples " + Path("train.csv") + " --queries " + Path("train.csv") +
           " --neighbors 0");
  EXPECT_EQ(r.code, 2) << r.output;
  r = Dtmr("tree fit --samples " + Path("train.csv") + " --out " + Path("t2.json") +
           " --class-weights nosuch=2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nosuch"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(Path("t2.json")));
  EXPECT_EQ(Dtmr("tree fit --samples " + Path("train.csv") + " --out " + Path("t4.json") +
                 " --class-weights motor=2.5,nominal=1")
                .code,
            0);
}

}  // namespace
