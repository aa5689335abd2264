// SPDX-License-Identifier: MIT
// The model file's reader (corrected_model.h): a well-formed file loads and predicts, and a
// bad one is refused with every problem of a stage listed, each at its own line and field.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "test_support.h"
#include "twincal/calib/corrected_model.h"
#include "twincal/calib/residual_model.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_reader.h"

namespace twincal::calib {
namespace {

constexpr char kSource[] = "test.model.yaml";
constexpr int kRows = 30;  // more than the 20 bad rows the reader lists one by one

// A nonparametric position model of the 2R arm: one shared kernel, kRows measurements of
// the nominal tool position (m) with the identity orientation. The header comes first (its
// line numbers are fixed: format 1, version 2, model 3, outputs 4, kernel 5).
std::string GoodModelText() {
  const kinematics::RobotModel robot =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  ResidualModelOptions o;
  o.outputs = ResidualOutputs::kPosition;
  o.gp.shared_kernel = true;
  const ResidualModel residual(robot, o);
  std::ostringstream os;
  os << "format: twincal-corrected-model\nversion: 1\nmodel: nonparametric\noutputs: position\n"
     << "kernel: {type: squared-exponential, ard: false, shared: true}\nkernels:\n";
  for (const Kernel& k : residual.kernels()) {
    os << "  - [";
    for (int p = 0; p < k.num_params(); ++p)
      os << (p ? ", " : "") << (p + 1 == k.num_params() ? -6 : 0);
    os << "]\n";
  }
  os << "base_urdf: |\n";
  std::istringstream urdf(kinematics::ExportUrdf(robot));
  for (std::string line; std::getline(urdf, line);) os << "  " << line << "\n";
  os << "measurements:\n";
  for (int i = 0; i < kRows; ++i) {
    Eigen::VectorXd q(2);
    q << 0.1 * i, -0.05 * i;
    const Eigen::Vector3d p = robot.ToolPose(q).translation();
    os << "  - [" << q[0] << ", " << q[1] << ", " << p.x() << ", " << p.y() << ", " << p.z()
       << ", 1, 0, 0, 0, 1]\n";
  }
  return os.str();
}

// The line (1-based) of the first line of `text` that starts with `prefix`.
int LineOf(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.rfind(prefix, 0) == 0) return n;
  }
  return 0;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The problems of loading `text`, or none when it loads.
std::vector<std::string> Problems(const std::string& text) {
  try {
    CorrectedModel::LoadString(text, kSource);
  } catch (const kinematics::YamlErrors& e) {
    return e.problems();
  }
  return {};
}

TEST(ModelFileTest, GoodFileLoadsAndPredictsTheNominalPose) {
  constexpr double kTolerance = 1e-3;  // m: the GP's mean residual of noiseless nominal data
  const CorrectedModel model = CorrectedModel::LoadString(GoodModelText(), kSource);
  EXPECT_EQ(model.kind(), ModelKind::kNonparametric);
  ASSERT_EQ(model.num_joints(), 2);
  Eigen::VectorXd q(2);
  q << 0.3, -0.2;
  EXPECT_TRUE(testing::PoseNear(model.Predict(q).X_meas_tool, model.base_model().ToolPose(q),
                                kTolerance, 10.0));
}

TEST(ModelFileTest, EveryHeaderProblemIsListedAtItsLine) {
  std::string text = GoodModelText();
  text = Replace(text, "version: 1", "version: 2");
  text = Replace(text, "type: squared-exponential", "type: squared-exponentail");
  text = Replace(text, "outputs: position\n", "outputs: position\nextra_key: 1\n");
  const std::vector<std::string> p = Problems(text);
  ASSERT_EQ(p.size(), 3u) << ::testing::PrintToString(p);
  const std::string s(kSource);
  EXPECT_EQ(p[0].rfind(s + ":2: version: expected 1", 0), 0u) << p[0];
  EXPECT_EQ(p[1].rfind(s + ":5: extra_key: unknown key", 0), 0u) << p[1];
  EXPECT_EQ(p[2].rfind(s + ":6: kernel.type: expected one of matern52, squared-exponential", 0), 0u)
      << p[2];
  EXPECT_NE(p[2].find("did you mean 'squared-exponential'"), std::string::npos) << p[2];
}

TEST(ModelFileTest, MissingRequiredFieldsAreAllNamed) {
  std::string text = GoodModelText();
  text = Replace(text, "model: nonparametric\n", "");
  text = Replace(text, "outputs: position\n", "");
  const std::vector<std::string> p = Problems(text);
  ASSERT_EQ(p.size(), 2u) << ::testing::PrintToString(p);
  EXPECT_NE(p[0].find("model: missing required field"), std::string::npos) << p[0];
  EXPECT_NE(p[1].find("outputs: missing required field"), std::string::npos) << p[1];
}

TEST(ModelFileTest, NumberProblemsOfKernelsAndRowsAreListedTogether) {
  std::string text = GoodModelText();
  const int kernel_line = LineOf(text, "  - [0, 0, -6]");
  text = Replace(text, "  - [0, 0, -6]", "  - [0, 99, -6]");
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const int row0 = LineOf(text, "measurements:") + 1;  // 1-based line of measurements[0]
  lines[row0 - 1] = "  - [abc, 0, 1, 0, 0, 1, 0, 0, 0, 1]";
  lines[row0 + 1] = "  - [0, 0, 1, 0, 0, 0, 0, 0, 0, 1]";  // measurements[2]: zero quaternion
  std::string bad;
  for (const std::string& l : lines) bad += l + "\n";
  const std::vector<std::string> p = Problems(bad);
  ASSERT_EQ(p.size(), 3u) << ::testing::PrintToString(p);
  const std::string s(kSource);
  EXPECT_EQ(p[0].rfind(s + ":" + std::to_string(kernel_line) + ": kernels[0][1]: expected", 0), 0u)
      << p[0];
  EXPECT_EQ(p[1].rfind(s + ":" + std::to_string(row0) + ": measurements[0][0]: expected", 0), 0u)
      << p[1];
  EXPECT_EQ(p[2].rfind(s + ":" + std::to_string(row0 + 2) +
                           ": measurements[2]: expected a non-zero orientation quaternion",
                       0),
            0u)
      << p[2];
}

TEST(ModelFileTest, ManyBadRowsAreCountedNotAllListed) {
  constexpr int kListedRows = 20;
  std::string text = GoodModelText();
  std::string bad;
  std::istringstream in(text);
  bool rows = false;
  for (std::string line; std::getline(in, line);) {
    if (rows) line = "  - [1, 2]";  // every row short
    rows = rows || line == "measurements:";
    bad += line + "\n";
  }
  const std::vector<std::string> p = Problems(bad);
  ASSERT_EQ(p.size(), kListedRows + 1u) << ::testing::PrintToString(p);
  EXPECT_NE(p[0].find("measurements[0]: expected 10 values, got 2"), std::string::npos) << p[0];
  EXPECT_NE(p.back().find("stopped at row 20 of " + std::to_string(kRows) + " after 20 bad rows"),
            std::string::npos)
      << p.back();
}

TEST(ModelFileTest, OutOfRangeValuesNameTheBound) {
  const std::string text = Replace(GoodModelText(), "  - [0, 0, -6]", "  - [0, 0, 1e300]");
  const std::vector<std::string> p = Problems(text);
  ASSERT_EQ(p.size(), 1u) << ::testing::PrintToString(p);
  EXPECT_NE(p[0].find("kernels[0][2]: expected a log-hyperparameter in [-50, 50]"),
            std::string::npos)
      << p[0];
}

}  // namespace
}  // namespace twincal::calib
