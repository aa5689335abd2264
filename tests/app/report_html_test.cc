// SPDX-License-Identifier: MIT
// WriteHtmlReport on a real run of the 2R arm: the page embeds the exported URDF with every
// mesh file in base64 (no file:// or package:// left), the journaled measurements and the
// hold-out errors; bad run files are refused naming file, line and column; a missing
// template is a run-time failure that says what to install. (The page itself is checked in
// Chromium by tests/browser.)
#include "report_html.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

constexpr int kBudget = 5;
constexpr int kTestSize = 20;
constexpr int kLinePoints = 50;  // scenarios/planar2r.yaml test_set.line.points

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string DecodeBase64(const std::string& s) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  unsigned bits = 0;
  int nbits = 0;
  for (char c : s) {
    const int v = value(c);
    if (v < 0) break;  // padding
    bits = (bits << 6) | static_cast<unsigned>(v);
    nbits += 6;
    if (nbits >= 8) {
      nbits -= 8;
      out += static_cast<char>((bits >> nbits) & 0xff);
    }
  }
  return out;
}

// The JSON the page embeds.
json PageData(const fs::path& page) {
  const std::string html = Slurp(page);
  const std::string open = "<script type=\"application/json\" id=\"twincal-data\">";
  const size_t a = html.find(open);
  const size_t b = html.find("</script>", a);
  EXPECT_NE(a, std::string::npos);
  return json::parse(html.substr(a + open.size(), b - a - open.size()));
}

class ReportHtmlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    run_ = new fs::path(fs::path(TWINCAL_BINARY_DIR) / "tests/app/tmp/report_html");
    fs::remove_all(*run_);
    fs::create_directories(run_->parent_path());
    const std::string cmd = std::string(TWINCAL_EXE) + " run " + TWINCAL_SOURCE_DIR +
                            "/scenarios/planar2r.yaml --quiet --no-plots --budget " +
                            std::to_string(kBudget) + " --test-size " + std::to_string(kTestSize) +
                            " --out " + run_->string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  static void TearDownTestSuite() { delete run_; }
  // A copy of the run to break.
  static fs::path CopyRun(const std::string& name) {
    const fs::path d = run_->parent_path() / name;
    fs::remove_all(d);
    fs::copy(*run_, d);
    return d;
  }
  static fs::path* run_;
};
fs::path* ReportHtmlTest::run_ = nullptr;

TEST_F(ReportHtmlTest, PageEmbedsRobotMeshesMeasurementsAndErrors) {
  if (ReportTemplatePath().empty()) GTEST_SKIP() << "no report template (web/node_modules)";
  const fs::path page = WriteHtmlReport(run_->string());
  ASSERT_TRUE(fs::exists(page));
  const json d = PageData(page);
  const json& run = d["run"];
  EXPECT_TRUE(d["sweep"].is_null());

  const json results = json::parse(Slurp(*run_ / "results.json"));
  EXPECT_EQ(run["robot"]["links"], results["robot"]["links"]);
  EXPECT_EQ(run["robot"]["joints"], json::array({"j1", "j2"}));
  // Every mesh of the arm is embedded byte for byte and referenced by its key.
  const std::string urdf = run["robot"]["urdf"];
  EXPECT_EQ(urdf.find("file://"), std::string::npos);
  EXPECT_EQ(urdf.find("package://"), std::string::npos);
  std::map<std::string, std::string> by_name;
  for (const auto& [key, m] : run["robot"]["meshes"].items()) {
    EXPECT_EQ(m["format"], "stl");
    EXPECT_NE(urdf.find("filename=\"" + key + "\""), std::string::npos) << key;
    by_name[fs::path(m["source"].get<std::string>()).filename().string()] =
        DecodeBase64(m["base64"]);
  }
  const fs::path meshes = fs::path(TWINCAL_SOURCE_DIR) / "meshes/planar2r";
  for (const char* f : {"base.stl", "link1.stl", "link2.stl"}) {
    ASSERT_TRUE(by_name.count(f)) << f;
    EXPECT_EQ(by_name[f], Slurp(meshes / f)) << f;
  }
  EXPECT_EQ(run["measurements"]["q"].size(), static_cast<size_t>(kBudget));
  EXPECT_EQ(run["measurements"]["p_base"].size(), static_cast<size_t>(kBudget));
  EXPECT_EQ(run["test"]["position_error"].size(), static_cast<size_t>(kTestSize + kLinePoints));
  EXPECT_EQ(run["line"]["s"].size(), static_cast<size_t>(kLinePoints));
  EXPECT_FALSE(run["results"]["scenario"].contains("text"));
}

TEST_F(ReportHtmlTest, BadErrorsCsvNamesFileLineAndColumn) {
  if (ReportTemplatePath().empty()) GTEST_SKIP() << "no report template (web/node_modules)";
  const fs::path d = CopyRun("report_html_bad_csv");
  // errors.csv: index,kind,ex_m,ey_m,ez_m,position_error_m,...; break file line 3, column 6.
  std::istringstream in(Slurp(d / "errors.csv"));
  std::ostringstream out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (n == 3) {
      size_t a = 0;
      for (int c = 0; c < 5; ++c) a = line.find(',', a) + 1;
      line.replace(a, line.find(',', a) - a, "oops");
    }
    out << line << '\n';
  }
  std::ofstream(d / "errors.csv") << out.str();
  try {
    WriteHtmlReport(d.string());
    FAIL() << "accepted a bad errors.csv";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("errors.csv:3: column 'position_error_m': expected a number, "
                                    "got \"oops\""));
  }
}

TEST_F(ReportHtmlTest, MissingTemplateSaysWhatToInstall) {
  ASSERT_EQ(setenv("TWINCAL_REPORT_TEMPLATE", "/nonexistent/report-template.html", 1), 0);
  try {
    WriteHtmlReport(run_->string());
    FAIL() << "wrote a page without a template";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/report-template.html"));
    EXPECT_THAT(e.what(), HasSubstr("scripts/setup.sh"));
  }
  unsetenv("TWINCAL_REPORT_TEMPLATE");
}

}  // namespace
}  // namespace twincal::app
