// SPDX-License-Identifier: MIT
#include "tell_input.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "twincal/calib/measurement_csv.h"
#include "json_error.h"
#include "twincal/kinematics/error.h"

namespace twincal::app {
namespace {

using kinematics::ModelError;

constexpr double kQuaternionNormTolerance = 1e-3;  // as the CSV reader
constexpr double kRotationOrthonormalTolerance = 1e-6;
// Largest |value| of a number (joint values in rad or m, positions in m, sigmas): the
// measurement CSV reader's cap (docs/calibration.md), far below where squares overflow.
constexpr double kMaxMagnitude = 1e6;
constexpr size_t kMaxFailureMessage = 500;  // characters of a "failed" message

bool Significant(const std::string& line) {
  const auto first = line.find_first_not_of(" \t\r");
  return first != std::string::npos && line[first] != '#';
}

std::vector<double> Numbers(const nlohmann::json& j, const std::string& key, size_t size,
                            const std::string& source, int line) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_array() || v.size() != size)
    throw ModelError(source, line, key,
                     "expected a list of " + std::to_string(size) + " numbers, got " + v.dump());
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>()) ||
        std::abs(x.get<double>()) > kMaxMagnitude)
      throw ModelError(source, line, key,
                       "expected finite numbers of magnitude at most 1e6, got " + x.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

double Sigma(const nlohmann::json& j, const std::string& key, double fallback,
             const std::string& source, int line) {
  if (!j.contains(key)) return fallback;
  const nlohmann::json& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 ||
      v.get<double>() > kMaxMagnitude)
    throw ModelError(source, line, key, "expected a number in [0, 1e6], got " + v.dump());
  return v.get<double>() > 0 ? v.get<double>() : fallback;
}

ToldMeasurement ParseJsonLine(const std::string& text, const Scenario& s, int n,
                              const std::string& source, int line) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number past double (1e400)
    throw ModelError(source, line, "", "not a JSON object: " + JsonErrorText(e));
  }
  if (!j.is_object()) throw ModelError(source, line, "", "expected a JSON object per line");
  static const char* kKeys[] = {"q",        "position",       "quaternion_wxyz", "rotation",
                                "sigma_position", "sigma_rotation", "unplanned", "failed"};
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* k : kKeys) known = known || key == k;
    if (!known)
      throw ModelError(source, line, key,
                       "unknown key (expected q, position, quaternion_wxyz or rotation, "
                       "sigma_position, sigma_rotation, unplanned; or q and failed)");
  }
  if (!j.contains("q")) throw ModelError(source, line, "q", "required");
  ToldMeasurement t;
  t.line = line;
  const std::vector<double> q = Numbers(j, "q", n, source, line);
  t.m.q = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
  if (j.contains("failed")) {
    const nlohmann::json& f = j.at("failed");
    if (!f.is_string() || f.get<std::string>().empty() ||
        f.get<std::string>().size() > kMaxFailureMessage)
      throw ModelError(source, line, "failed",
                       "expected a non-empty message of at most 500 characters, got " +
                           f.dump().substr(0, 80));
    if (j.size() != 2)
      throw ModelError(source, line, "failed",
                       "a failed pose has only q and failed (no measurement, not unplanned)");
    t.failed = f.get<std::string>();
    return t;
  }
  if (!j.contains("position")) throw ModelError(source, line, "position", "required");
  const std::vector<double> p = Numbers(j, "position", 3, source, line);
  t.m.X_meas_tool = Eigen::Isometry3d::Identity();
  t.m.X_meas_tool.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  if (j.contains("quaternion_wxyz") && j.contains("rotation"))
    throw ModelError(source, line, "rotation", "give quaternion_wxyz or rotation, not both");
  if (j.contains("quaternion_wxyz")) {
    const std::vector<double> w = Numbers(j, "quaternion_wxyz", 4, source, line);
    Eigen::Quaterniond quat(w[0], w[1], w[2], w[3]);
    if (std::abs(quat.norm() - 1.0) > kQuaternionNormTolerance)
      throw ModelError(source, line, "quaternion_wxyz",
                       "expected a unit quaternion (norm within 1e-3 of 1), norm " +
                           std::to_string(quat.norm()));
    t.m.X_meas_tool.linear() = quat.normalized().toRotationMatrix();
  } else if (j.contains("rotation")) {
    const std::vector<double> r = Numbers(j, "rotation", 9, source, line);
    const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        r.data());
    const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > kRotationOrthonormalTolerance || R.determinant() <= 0)
      throw ModelError(source, line, "rotation",
                       "expected a rotation matrix (orthonormal within 1e-6, determinant +1)");
    t.m.X_meas_tool.linear() = R;
  } else if (!s.twin.sensor.position_only()) {
    throw ModelError(source, line, "quaternion_wxyz",
                     "required for this scenario's pose sensor (or give rotation)");
  }
  t.m.position_only = s.twin.sensor.position_only();
  t.m.sigma_position = Sigma(j, "sigma_position", s.twin.sensor.sigma_position, source, line);
  t.m.sigma_rotation = s.twin.sensor.position_only()
                           ? 0.0
                           : Sigma(j, "sigma_rotation", s.twin.sensor.sigma_rotation, source, line);
  if (j.contains("unplanned")) {
    if (!j.at("unplanned").is_boolean())
      throw ModelError(source, line, "unplanned", "expected true or false");
    t.unplanned = j.at("unplanned").get<bool>();
  }
  return t;
}

}  // namespace

std::vector<ToldMeasurement> ParseTellInput(const std::string& text, const Scenario& s,
                                            int num_joints, const std::string& source,
                                            bool all_unplanned) {
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
  }
  std::vector<ToldMeasurement> out;
  size_t first = 0;
  while (first < lines.size() && !Significant(lines[first])) ++first;
  if (first == lines.size()) return out;
  if (lines[first][lines[first].find_first_not_of(" \t\r")] == '{') {
    for (size_t i = first; i < lines.size(); ++i) {
      if (!Significant(lines[i])) continue;
      out.push_back(ParseJsonLine(lines[i], s, num_joints, source, static_cast<int>(i) + 1));
      out.back().unplanned = out.back().unplanned || all_unplanned;
    }
    return out;
  }
  // CSV: the reader checks every field; the data lines follow the header.
  const std::vector<calib::Measurement> ms = calib::ParseMeasurementsCsv(text, num_joints, source);
  size_t k = 0;
  for (size_t i = first + 1; i < lines.size() && k < ms.size(); ++i) {
    if (!Significant(lines[i])) continue;
    ToldMeasurement t;
    t.m = ms[k++];
    t.line = static_cast<int>(i) + 1;
    t.unplanned = all_unplanned;
    if (t.m.position_only != s.twin.sensor.position_only())
      throw ModelError(source, t.line, "",
                       s.twin.sensor.position_only()
                           ? "the scenario's sensor measures position only: use the columns "
                             "q1..qn,x,y,z[,sigma_position]"
                           : "the scenario's sensor measures the pose: the quaternion columns "
                             "qw,qx,qy,qz are needed");
    if (t.m.sigma_position <= 0) t.m.sigma_position = s.twin.sensor.sigma_position;
    if (s.twin.sensor.position_only())
      t.m.sigma_rotation = 0;
    else if (t.m.sigma_rotation <= 0)
      t.m.sigma_rotation = s.twin.sensor.sigma_rotation;
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace twincal::app
