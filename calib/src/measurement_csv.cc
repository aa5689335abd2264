// SPDX-License-Identifier: MIT
#include "twincal/calib/measurement_csv.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "twincal/kinematics/error.h"

namespace twincal::calib {
namespace {

// Largest |value| of a cell (joint values in rad or m, positions in m, sigmas): far beyond
// any arm, far below where squares overflow. Documented in docs/calibration.md.
constexpr double kMaxCsvMagnitude = 1e6;

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t\r");
    const auto e = item.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : item.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::vector<std::string> ExpectedColumns(int n, bool position_only, bool sigmas) {
  std::vector<std::string> c;
  for (int i = 1; i <= n; ++i) c.push_back("q" + std::to_string(i));
  for (const char* s : {"x", "y", "z"}) c.emplace_back(s);
  if (!position_only) {
    for (const char* s : {"qw", "qx", "qy", "qz"}) c.emplace_back(s);
  }
  if (sigmas) {
    c.emplace_back("sigma_position");
    if (!position_only) c.emplace_back("sigma_rotation");
  }
  return c;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

}  // namespace

std::vector<Measurement> ParseMeasurementsCsv(const std::string& text, int num_joints,
                                              const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::vector<std::string> header;
  while (header.empty() && std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    header = SplitCsv(line);
  }
  if (header.empty()) throw kinematics::ModelError(source, number, "", "no header line");
  bool matched = false, position_only = false, sigmas = false;
  for (const bool po : {false, true}) {
    for (const bool sg : {false, true}) {
      if (header == ExpectedColumns(num_joints, po, sg)) {
        matched = true;
        position_only = po;
        sigmas = sg;
      }
    }
  }
  if (!matched) {
    throw kinematics::ModelError(
        source, number, "header",
        "expected the columns \"" + Join(ExpectedColumns(num_joints, false, false)) +
            "\" (optionally with sigma_position,sigma_rotation) or \"" +
            Join(ExpectedColumns(num_joints, true, false)) + "\" (position only) for a " +
            std::to_string(num_joints) + "-joint robot, got \"" + Join(header) + "\"");
  }
  std::vector<Measurement> out;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size()) {
      throw kinematics::ModelError(source, number, "",
                                   "expected " + std::to_string(header.size()) + " columns, got " +
                                       std::to_string(cells.size()));
    }
    std::vector<double> v(cells.size());
    for (size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      v[c] = std::strtod(cells[c].c_str(), &end);
      // The whole cell must be the number: "0.2\0garbage" stops strtod at the NUL byte.
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size() ||
          !std::isfinite(v[c]) || std::abs(v[c]) > kMaxCsvMagnitude) {
        std::string shown;
        for (char ch : cells[c].substr(0, 40)) shown += ch == '\0' ? std::string("\\0") : std::string(1, ch);
        throw kinematics::ModelError(source, number, "column '" + header[c] + "'",
                                     "expected a finite number, got \"" + shown +
                                         "\" (magnitude at most 1e6, in rad or m)");
      }
    }
    Measurement m;
    m.q = Eigen::Map<Eigen::VectorXd>(v.data(), num_joints);
    m.position_only = position_only;
    m.X_meas_tool.translation() =
        Eigen::Vector3d(v[num_joints], v[num_joints + 1], v[num_joints + 2]);
    int next = num_joints + 3;
    if (!position_only) {
      Eigen::Quaterniond q(v[next], v[next + 1], v[next + 2], v[next + 3]);
      if (std::abs(q.norm() - 1.0) > 1e-3) {
        std::ostringstream os;
        os << "expected a unit quaternion (qw, qx, qy, qz), got norm " << q.norm();
        throw kinematics::ModelError(source, number, "column 'qw'", os.str());
      }
      m.X_meas_tool.linear() = q.normalized().toRotationMatrix();
      next += 4;
    }
    if (sigmas) {
      m.sigma_position = v[next++];
      if (!position_only) m.sigma_rotation = v[next++];
      if (m.sigma_position < 0 || m.sigma_rotation < 0) {
        throw kinematics::ModelError(source, number, "column 'sigma_position'",
                                     "expected non-negative sigmas");
      }
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<Measurement> LoadMeasurementsCsv(const std::string& path, int num_joints) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw kinematics::ModelError(path, 0, "", "cannot open the file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseMeasurementsCsv(ss.str(), num_joints, path);
}

std::string FormatMeasurementsCsv(const std::vector<Measurement>& measurements) {
  std::ostringstream os;
  os << std::setprecision(17);
  if (measurements.empty()) return {};
  const int n = static_cast<int>(measurements.front().q.size());
  bool position_only = true;
  for (const auto& m : measurements) position_only = position_only && m.position_only;
  os << Join(ExpectedColumns(n, position_only, true)) << "\n";
  for (const Measurement& m : measurements) {
    for (int i = 0; i < n; ++i) os << m.q[i] << ",";
    const Eigen::Vector3d p = m.X_meas_tool.translation();
    os << p.x() << "," << p.y() << "," << p.z();
    if (!position_only) {
      Eigen::Quaterniond q(m.X_meas_tool.linear());
      if (q.w() < 0) q.coeffs() *= -1;
      os << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z();
    }
    os << "," << m.sigma_position;
    if (!position_only) os << "," << m.sigma_rotation;
    os << "\n";
  }
  return os.str();
}

}  // namespace twincal::calib
