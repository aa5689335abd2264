// SPDX-License-Identifier: MIT
#include "scenario_checker.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "scenario.h"
#include "twincal/kinematics/pose.h"

namespace twincal::app::scenario_internal {

bool Exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec) && !ec;
}

std::string Describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "\"" + n.Scalar() + "\"";
}

const std::function<bool(double)> kNonNegative = [](double v) { return v >= 0; };
const std::function<bool(double)> kPositive = [](double v) { return v > 0; };

int Checker::Line(const YAML::Node& n) const {
  if (!n.IsDefined()) return 0;
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

void Checker::Error(int line, const std::string& path, const std::string& message) {
  std::string s = source_;
  if (line > 0) s += ":" + std::to_string(line);
  s += ": ";
  if (!path.empty()) s += path + ": ";
  problems_.push_back({line, s + message});
}

bool Checker::CheckMap(const YAML::Node& map, const std::string& path,
                       const std::vector<std::string>& allowed) {
  if (!map.IsMap()) {
    Error(map, path, "expected a mapping, got " + Describe(map));
    return false;
  }
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string msg = "unknown key '" + key + "'";
    const std::string near = Nearest(key, allowed);
    if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    Error(kv.first, Join(path, key), msg);
  }
  return true;
}

std::string Checker::Nearest(const std::string& word, const std::vector<std::string>& allowed) {
  std::string best;
  int best_d = std::numeric_limits<int>::max();
  for (const auto& a : allowed) {
    const int d = EditDistance(word, a);
    if (d < best_d) best_d = d, best = a;
  }
  const int limit = std::max<int>(2, static_cast<int>(word.size()) / 4);
  return best_d <= limit ? best : "";
}

namespace {

// The scalar n as a T, or nullopt when it is not a scalar or does not convert.
template <typename T>
std::optional<T> ScalarAs(const YAML::Node& n) {
  if (!n.IsScalar()) return std::nullopt;
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

}  // namespace

// Largest |value| of any scenario number (docs/scenarios.md): far beyond any arm, noise,
// mass or stiffness, far below where squares overflow.
constexpr double kMaxMagnitude = 1e9;

std::optional<double> Checker::Number(const YAML::Node& n, const std::string& path,
                                      const std::string& expected,
                                      const std::function<bool(double)>& ok) {
  const std::optional<double> v = ScalarAs<double>(n);
  if (!v || !std::isfinite(*v) || (ok && !ok(*v))) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  if (std::abs(*v) > kMaxMagnitude) {  // e.g. a DH error of 1e300 m squares to infinity
    Error(n, path, "expected " + expected + " of magnitude at most 1e9, got " + Describe(n));
    return std::nullopt;
  }
  return v;
}

std::optional<long long> Checker::Integer(const YAML::Node& n, const std::string& path,
                                          const std::string& expected, long long lo, long long hi) {
  const std::optional<long long> v = ScalarAs<long long>(n);
  if (!v || *v < lo || *v > hi) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  return v;
}

std::optional<bool> Checker::Bool(const YAML::Node& n, const std::string& path) {
  const std::optional<bool> v = ScalarAs<bool>(n);
  if (!v) Error(n, path, "expected true or false, got " + Describe(n));
  return v;
}

std::optional<std::string> Checker::String(const YAML::Node& n, const std::string& path,
                                           const std::string& expected) {
  if (!n.IsScalar()) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  return n.Scalar();
}

std::optional<std::string> Checker::Enum(const YAML::Node& n, const std::string& path,
                                         const std::vector<std::string>& allowed) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  if (!n.IsScalar()) {
    Error(n, path, "expected one of " + list + ", got " + Describe(n));
    return std::nullopt;
  }
  const std::string v = n.Scalar();
  if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
  std::string msg = "expected one of " + list + ", got " + Describe(n);
  const std::string near = Nearest(v, allowed);
  if (!near.empty()) msg += " (did you mean '" + near + "'?)";
  Error(n, path, msg);
  return std::nullopt;
}

std::optional<std::vector<double>> Checker::Numbers(const YAML::Node& n, const std::string& path,
                                                    const std::string& expected,
                                                    const std::function<bool(double)>& ok,
                                                    int exact_size) {
  if (!n.IsSequence()) {
    Error(n, path, "expected a list (" + expected + " each), got " + Describe(n));
    return std::nullopt;
  }
  if (exact_size >= 0 && static_cast<int>(n.size()) != exact_size) {
    Error(n, path,
          "expected " + std::to_string(exact_size) + " values, got " + std::to_string(n.size()));
    return std::nullopt;
  }
  std::vector<double> out;
  bool good = true;
  for (size_t i = 0; i < n.size(); ++i) {
    auto v = Number(n[i], Index(path, i), expected, ok);
    if (v)
      out.push_back(*v);
    else
      good = false;
  }
  if (!good) return std::nullopt;
  return out;
}

std::optional<Eigen::Vector3d> Checker::Vector3(const YAML::Node& n, const std::string& path,
                                                const std::string& expected) {
  auto v = Numbers(n, path, expected, {}, 3);
  if (!v) return std::nullopt;
  return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
}

std::optional<Eigen::Isometry3d> Checker::Pose(const YAML::Node& n, const std::string& path) {
  if (!CheckMap(n, path, {"xyz", "rpy"})) return std::nullopt;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  if (n["xyz"]) {
    if (auto v = Vector3(n["xyz"], Join(path, "xyz"), "a position in m")) xyz = *v;
  }
  if (n["rpy"]) {
    if (auto v = Vector3(n["rpy"], Join(path, "rpy"), "an angle in rad")) rpy = *v;
  }
  return kinematics::IsometryFromXyzRpy(xyz, rpy);
}

std::vector<std::string> Checker::Sorted() const {
  std::vector<std::pair<int, std::string>> p = problems_;
  std::stable_sort(p.begin(), p.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (auto& [line, text] : p) out.push_back(std::move(text));
  return out;
}

}  // namespace twincal::app::scenario_internal
