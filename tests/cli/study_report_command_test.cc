// lvicalib study-report: the comparison study's HTML and PDF from a
// runs.csv, on draws whose statistics are known, and its refusals.
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "cli/cli_runner.h"
#include "io/test_bags.h"

namespace lvicalib {
namespace {

using testing::CliRun;
using testing::RunCli;

const char* const kDof[14] = {"I_C_rx", "I_C_ry", "I_C_rz", "I_C_x", "I_C_y", "I_C_z", "I_L_rx",
                              "I_L_ry", "I_L_rz", "I_L_x", "I_L_y", "I_L_z", "dt_I_C", "dt_I_L"};

std::string Header() {
  std::string h = "rig,seed,outcome,mode,estimator,nees,dof,nees_extrinsics,dof_extrinsics,err_C_L_deg,err_C_L_mm,"
                  "sigma_C_L_deg,sigma_C_L_mm";
  for (const char* p : {"z_", "e_", "b_"}) {
    for (const char* d : kDof) h += std::string(",") + p + d;
  }
  return h + ",reason\n";
}

// 60 draws of a consistent estimator at its bound: every error drawn from
// the stated sigma, which equals the bound. The chain's T_C_L error is
// twice the joint's.
std::string ConsistentRuns(double bound_factor) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  std::ostringstream csv;
  csv << Header();
  for (int seed = 1; seed <= 60; ++seed) {
    for (const char* est : {"filtered", "smoothed"}) {
      double nees = 0;
      std::string z, e, b;
      for (int i = 0; i < 14; ++i) {
        const double sigma = (i % 6) < 3 ? 1e-4 : 1e-3;
        const double zi = n01(rng);
        nees += zi * zi;
        z += "," + std::to_string(zi);
        e += "," + std::to_string(zi * sigma);
        b += "," + std::to_string(sigma * bound_factor);
      }
      const double err_deg = 0.005 + 0.001 * std::abs(n01(rng)), err_mm = 0.3 + 0.1 * std::abs(n01(rng));
      csv << "rigA," << seed << ",ok,joint," << est << "," << nees << ",14,0,12," << err_deg << "," << err_mm
          << ",0.01,1" << z << e << b << ",\n";
      csv << "rigA," << seed << ",ok,chain," << est << ",,,,," << 2 * err_deg << "," << 2 * err_mm << ",0.02,2";
      for (int i = 0; i < 42; ++i) csv << ",";
      csv << ",\n";
    }
  }
  return csv.str();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(StudyReportCommand, WritesTheStudyOfKnownDraws) {
  const std::string dir = testing::TempDir("study_report");
  std::ofstream(dir + "/runs.csv") << ConsistentRuns(1.0);
  CliRun r = RunCli("study-report " + dir + "/runs.csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The headline: consistent, efficiency near 1 (60 draws: +-0.09), the
  // joint T_C_L better than the chain in every draw.
  EXPECT_NE(r.output.find("rigA           joint      smoothed   60   14"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("consistent"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("joint better in 60), "), std::string::npos) << r.output;
  const std::string html = Slurp(dir + "/study.html");
  EXPECT_GE(Count(html, "<svg"), 4);
  EXPECT_NE(html.find("RMSE/bound"), std::string::npos);
  EXPECT_NE(html.find("mean NEES 14.01 over 60 draws (dof 14"), std::string::npos);
  EXPECT_EQ(Slurp(dir + "/study.pdf").rfind("%PDF", 0), 0u);
  // The worst efficiency over 14 DoF at the bound stays within the
  // Monte-Carlo error; at a bound twice too small it reads 2.
  const size_t at = r.output.find("joint      smoothed");
  ASSERT_NE(at, std::string::npos);
  std::istringstream line(r.output.substr(at, r.output.find('\n', at) - at));
  std::string w;
  std::vector<std::string> words;
  while (line >> w) words.push_back(w);
  ASSERT_GE(words.size(), 9u) << r.output;  // from the mode on
  EXPECT_NEAR(std::stod(words[words.size() - 2]), 1.0, 0.3) << r.output;
  std::ofstream(dir + "/runs2.csv") << ConsistentRuns(0.5);
  CliRun r2 = RunCli("study-report " + dir + "/runs2.csv --out " + dir + "/half");
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const size_t at2 = r2.output.find("joint      smoothed");
  std::istringstream line2(r2.output.substr(at2, r2.output.find('\n', at2) - at2));
  words.clear();
  while (line2 >> w) words.push_back(w);
  EXPECT_NEAR(std::stod(words[words.size() - 2]), 2.0, 0.6) << r2.output;
}

TEST(StudyReportCommand, BadRunsAreRefusedWithFileLineAndColumn) {
  const std::string dir = testing::TempDir("study_report_bad");
  std::string csv = ConsistentRuns(1.0);
  // The second data row's first error: not a number.
  const size_t row2 = csv.find('\n', csv.find('\n') + 1) + 1;
  std::ofstream(dir + "/runs.csv") << csv.substr(0, row2) + "rigA,1,ok,joint,smoothed,abc" +
                                          csv.substr(csv.find(",14,", row2));
  CliRun r = RunCli("study-report " + dir + "/runs.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("runs.csv line 3, column nees: 'abc' is not a number"), std::string::npos) << r.output;
  std::ofstream(dir + "/cols.csv") << "seed,outcome,mode\n1,ok,joint\n";
  r = RunCli("study-report " + dir + "/cols.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("cols.csv line 1: no column 'estimator'"), std::string::npos) << r.output;
  std::ofstream(dir + "/none.csv") << Header() << "rigA,1,refused,,,,,,,,,,";
  r = RunCli("study-report " + dir + "/none.csv");
  EXPECT_NE(r.exit_code, 0);
  r = RunCli("study-report " + dir + "/missing.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("missing.csv: cannot open"), std::string::npos) << r.output;
  r = RunCli("study-report");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("give the study's runs.csv"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace lvicalib
