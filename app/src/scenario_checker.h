// SPDX-License-Identifier: MIT
// The scenario reader's diagnostics (private to app/): a Checker collects every problem as
// "FILE:LINE: FIELD.PATH: message" and reads typed values from YAML nodes; its Bind* helpers
// bind one optional field of a mapping, so that a new field of a section is one line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace twincal::app::scenario_internal {

/// Whether a file named in the scenario exists; false (not an exception) for a name the
/// file system cannot even look up (a component past NAME_MAX, a loop of links).
bool Exists(const std::string& path);

/// What a node holds, for "got ..." in messages.
std::string Describe(const YAML::Node& n);

extern const std::function<bool(double)> kNonNegative;
extern const std::function<bool(double)> kPositive;

/// Collects problems with file:line: path prefixes and reads typed values.
class Checker {
 public:
  explicit Checker(std::string source) : source_(std::move(source)) {}

  int Line(const YAML::Node& n) const;
  void Error(int line, const std::string& path, const std::string& message);
  void Error(const YAML::Node& n, const std::string& path, const std::string& message) {
    Error(Line(n), path, message);
  }

  /// Unknown keys are errors, with the nearest allowed key suggested.
  bool CheckMap(const YAML::Node& map, const std::string& path,
                const std::vector<std::string>& allowed);
  static std::string Nearest(const std::string& word, const std::vector<std::string>& allowed);
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  // Typed reads: the value, or nullopt after recording "expected EXPECTED, got ...".
  std::optional<double> Number(const YAML::Node& n, const std::string& path,
                               const std::string& expected,
                               const std::function<bool(double)>& ok = {});
  std::optional<long long> Integer(const YAML::Node& n, const std::string& path,
                                   const std::string& expected, long long lo,
                                   long long hi = std::numeric_limits<long long>::max());
  std::optional<bool> Bool(const YAML::Node& n, const std::string& path);
  std::optional<std::string> String(const YAML::Node& n, const std::string& path,
                                    const std::string& expected = "a string");
  std::optional<std::string> Enum(const YAML::Node& n, const std::string& path,
                                  const std::vector<std::string>& allowed);
  /// A list of numbers, each `ok`, of exact_size entries when >= 0.
  std::optional<std::vector<double>> Numbers(const YAML::Node& n, const std::string& path,
                                             const std::string& expected,
                                             const std::function<bool(double)>& ok = {},
                                             int exact_size = -1);
  std::optional<Eigen::Vector3d> Vector3(const YAML::Node& n, const std::string& path,
                                         const std::string& expected);
  /// {xyz: [m], rpy: [rad]}
  std::optional<Eigen::Isometry3d> Pose(const YAML::Node& n, const std::string& path);

  // One optional field `key` of `map` (path: the map's), stored in *out when present and
  // valid; absent leaves *out as it is.
  void BindNumber(const YAML::Node& map, const std::string& path, const char* key, double* out,
                  const std::string& expected, const std::function<bool(double)>& ok = {}) {
    if (!map[key]) return;
    if (auto v = Number(map[key], Join(path, key), expected, ok)) *out = *v;
  }
  template <typename T>
  void BindInteger(const YAML::Node& map, const std::string& path, const char* key, T* out,
                   const std::string& expected, long long lo,
                   long long hi = std::numeric_limits<long long>::max()) {
    if (!map[key]) return;
    if (auto v = Integer(map[key], Join(path, key), expected, lo, hi)) *out = static_cast<T>(*v);
  }
  void BindBool(const YAML::Node& map, const std::string& path, const char* key, bool* out) {
    if (!map[key]) return;
    if (auto v = Bool(map[key], Join(path, key))) *out = *v;
  }
  void BindString(const YAML::Node& map, const std::string& path, const char* key, std::string* out,
                  const std::string& expected = "a string") {
    if (!map[key]) return;
    if (auto v = String(map[key], Join(path, key), expected)) *out = *v;
  }
  void BindVector3(const YAML::Node& map, const std::string& path, const char* key,
                   Eigen::Vector3d* out, const std::string& expected) {
    if (!map[key]) return;
    if (auto v = Vector3(map[key], Join(path, key), expected)) *out = *v;
  }
  void BindPose(const YAML::Node& map, const std::string& path, const char* key,
                Eigen::Isometry3d* out) {
    if (!map[key]) return;
    if (auto v = Pose(map[key], Join(path, key))) *out = *v;
  }
  /// `table`: the allowed names (in the order the message lists them) and their values.
  template <typename T>
  void BindEnum(const YAML::Node& map, const std::string& path, const char* key,
                const std::vector<std::pair<std::string, T>>& table, T* out) {
    if (!map[key]) return;
    std::vector<std::string> names;
    for (const auto& entry : table) names.push_back(entry.first);
    const auto v = Enum(map[key], Join(path, key), names);
    if (!v) return;
    for (const auto& entry : table) {
      if (entry.first == *v) *out = entry.second;
    }
  }

  /// One key of a section and how it is bound: the section's table lists each key once.
  struct Field {
    const char* key;
    std::function<void(Checker& c, const YAML::Node& map, const std::string& path)> bind;
  };
  /// CheckMap against the fields' keys (unknown keys and near misses), then every field bound
  /// in table order. False (and nothing bound) when `map` is not a mapping.
  bool BindFields(const YAML::Node& map, const std::string& path,
                  const std::vector<Field>& fields) {
    std::vector<std::string> keys;
    for (const Field& f : fields) keys.push_back(f.key);
    if (!CheckMap(map, path, keys)) return false;
    for (const Field& f : fields) f.bind(*this, map, path);
    return true;
  }

  bool empty() const { return problems_.empty(); }
  /// The problems in file order (stable: same-line problems keep their order).
  std::vector<std::string> Sorted() const;

 private:
  std::string source_;
  std::vector<std::pair<int, std::string>> problems_;
};

// Table entries for Checker::BindFields: the key once, the target and what is expected.
inline Checker::Field NumberField(const char* key, double* out, std::string expected,
                                  std::function<bool(double)> ok = {}) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindNumber(map, path, key, out, expected, ok);
          }};
}
template <typename T>
Checker::Field IntegerField(const char* key, T* out, std::string expected, long long lo,
                            long long hi = std::numeric_limits<long long>::max()) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindInteger(map, path, key, out, expected, lo, hi);
          }};
}
inline Checker::Field BoolField(const char* key, bool* out) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindBool(map, path, key, out);
          }};
}
inline Checker::Field Vector3Field(const char* key, Eigen::Vector3d* out, std::string expected) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindVector3(map, path, key, out, expected);
          }};
}
inline Checker::Field PoseField(const char* key, Eigen::Isometry3d* out) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindPose(map, path, key, out);
          }};
}
template <typename T>
Checker::Field EnumField(const char* key, std::vector<std::pair<std::string, T>> table, T* out) {
  return {key, [=](Checker& c, const YAML::Node& map, const std::string& path) {
            c.BindEnum(map, path, key, table, out);
          }};
}

}  // namespace twincal::app::scenario_internal
