// SPDX-License-Identifier: MIT
#include "twincal/kinematics/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "twincal/kinematics/pose.h"

namespace twincal::kinematics {

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

YamlErrors::YamlErrors(std::vector<ModelError> problems)
    : ModelError(problems.at(0).source(), problems[0].line(), problems[0].element(),
                 problems[0].message()) {
  for (const ModelError& p : problems) {
    texts_.push_back(p.what());
    all_ += (all_.empty() ? "" : "\n") + texts_.back();
  }
}

const std::function<bool(double)> kNonNegative = [](double v) { return v >= 0; };
const std::function<bool(double)> kPositive = [](double v) { return v > 0; };

YAML::Node YamlReader::Parse(const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {  // a syntax error, or nesting too deep
    Error(e.mark.line + 1, "", "malformed YAML: " + e.msg);
    ThrowIfErrors();
  }
  CheckNoDuplicateKeys(root);
  ThrowIfErrors();
  return root;
}

std::string YamlReader::ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw YamlErrors({ModelError(path, 0, "", "cannot open the file")});
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// yaml-cpp keeps both entries of a repeated key and lookups silently see the first.
// Iterative (an explicit stack): no recursion on the file's nesting.
void YamlReader::CheckNoDuplicateKeys(const YAML::Node& root) {
  std::vector<std::pair<YAML::Node, std::string>> stack = {{root, ""}};
  while (!stack.empty()) {
    const auto [node, path] = stack.back();
    stack.pop_back();
    if (node.IsMap()) {
      std::map<std::string, int> seen;  // key -> line of its first occurrence
      for (const auto& kv : node) {
        const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
        const std::string field = Join(path, key);
        const auto [it, added] = seen.emplace(key, Line(kv.first));
        if (!added && kv.first.IsScalar()) {
          Error(kv.first, field,
                "duplicate key (first given at line " + std::to_string(it->second) +
                    "); give each key once");
        }
        stack.emplace_back(kv.second, field);
      }
    } else if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i) stack.emplace_back(node[i], Index(path, i));
    }
  }
}

void YamlReader::ThrowIfErrors() const {
  if (problems_.empty()) return;
  std::vector<std::pair<int, ModelError>> p = problems_;
  std::stable_sort(p.begin(), p.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<ModelError> sorted;
  for (auto& entry : p) sorted.push_back(std::move(entry.second));
  throw YamlErrors(std::move(sorted));
}

std::vector<std::string> YamlReader::Sorted() const {
  try {
    ThrowIfErrors();
  } catch (const YamlErrors& e) {
    return e.problems();
  }
  return {};
}

int YamlReader::Line(const YAML::Node& n) {
  if (!n.IsDefined()) return 0;
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

void YamlReader::Error(int line, const std::string& path, const std::string& message) {
  problems_.push_back({line, ModelError(source_, line, path, message)});
}

namespace {

// The node reached from `n` along `field` ("a.b[2].c"), stopping at the last one present.
YAML::Node Deepest(const YAML::Node& n, const std::string& field) {
  if (field.empty()) return n;
  const size_t end = field.find_first_of(".[", 1);
  if (field[0] == '[') {
    const size_t close = field.find(']');
    if (close == std::string::npos || !n.IsSequence()) return n;
    const size_t i = std::strtoul(field.c_str() + 1, nullptr, 10);
    if (i >= n.size()) return n;
    const size_t next = close + 1 < field.size() && field[close + 1] == '.' ? close + 2 : close + 1;
    return Deepest(n[i], field.substr(next));
  }
  const std::string key = field.substr(0, end);
  if (!n.IsMap() || !n[key]) return n;
  const size_t next = end == std::string::npos ? field.size() : end + (field[end] == '.' ? 1 : 0);
  return Deepest(n[key], field.substr(next));
}

}  // namespace

void YamlReader::ErrorBelow(const YAML::Node& section, const std::string& path,
                            const std::string& error) {
  const size_t colon = error.find(": ");
  const std::string field = colon == std::string::npos ? "" : error.substr(0, colon);
  const std::string message = colon == std::string::npos ? error : error.substr(colon + 2);
  Error(Deepest(section, field), Join(path, field), message);
}

void YamlReader::Warning(const YAML::Node& n, const std::string& path, const std::string& message) {
  warnings_.push_back(ModelError(source_, Line(n), path, "warning: " + message).what());
  std::cerr << warnings_.back() << "\n";
}

std::string YamlReader::Describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "\"" + n.Scalar() + "\"";
}

std::string YamlReader::Nearest(const std::string& word, const std::vector<std::string>& allowed) {
  std::string best;
  int best_d = std::numeric_limits<int>::max();
  for (const auto& a : allowed) {
    const int d = EditDistance(word, a);
    if (d < best_d) best_d = d, best = a;
  }
  const int limit = std::max<int>(2, static_cast<int>(word.size()) / 4);
  return best_d <= limit ? best : "";
}

bool YamlReader::CheckMap(const YAML::Node& map, const std::string& path,
                          const std::vector<std::string>& allowed) {
  if (!map.IsMap()) {
    Error(map, path, "expected a mapping, got " + Describe(map));
    return false;
  }
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) {  // found by fuzz_dh_yaml: a mapping or list used as a key
      Error(kv.first, path, "expected a plain key (a name), got " + Describe(kv.first));
      continue;
    }
    const std::string key = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string msg = "unknown key '" + key + "'";
    const std::string near = Nearest(key, allowed);
    if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    Error(kv.first, Join(path, key), msg);
  }
  return true;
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

std::optional<double> YamlReader::Number(const YAML::Node& n, const std::string& path,
                                         const std::string& expected,
                                         const std::function<bool(double)>& ok) {
  const std::optional<double> v = ScalarAs<double>(n);
  if (!v || (limits_.finite && !std::isfinite(*v)) || (ok && !ok(*v))) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  if (std::isfinite(*v) && std::abs(*v) > std::pow(10.0, limits_.max_exponent)) {
    Error(n, path,
          "expected " + expected + " of magnitude at most 1e" +
              std::to_string(limits_.max_exponent) + ", got " + Describe(n));
    return std::nullopt;
  }
  return v;
}

std::optional<long long> YamlReader::Integer(const YAML::Node& n, const std::string& path,
                                             const std::string& expected, long long lo,
                                             long long hi) {
  const std::optional<long long> v = ScalarAs<long long>(n);
  if (!v || *v < lo || *v > hi) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  return v;
}

std::optional<bool> YamlReader::Bool(const YAML::Node& n, const std::string& path) {
  const std::optional<bool> v = ScalarAs<bool>(n);
  if (!v) Error(n, path, "expected true or false, got " + Describe(n));
  return v;
}

std::optional<std::string> YamlReader::String(const YAML::Node& n, const std::string& path,
                                              const std::string& expected) {
  if (!n.IsScalar()) {
    Error(n, path, "expected " + expected + ", got " + Describe(n));
    return std::nullopt;
  }
  return n.Scalar();
}

std::optional<std::string> YamlReader::Enum(const YAML::Node& n, const std::string& path,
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

std::optional<std::vector<double>> YamlReader::Numbers(const YAML::Node& n, const std::string& path,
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

std::optional<Eigen::Vector3d> YamlReader::Vector3(const YAML::Node& n, const std::string& path,
                                                   const std::string& expected) {
  auto v = Numbers(n, path, expected, {}, 3);
  if (!v) return std::nullopt;
  return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
}

std::optional<Eigen::Isometry3d> YamlReader::Pose(const YAML::Node& n, const std::string& path) {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  if (!BindFields(n, path,
                  {Vector3Field("xyz", &xyz, "a position in m"),
                   Vector3Field("rpy", &rpy, "an angle in rad")}))
    return std::nullopt;
  return IsometryFromXyzRpy(xyz, rpy);
}

bool YamlReader::BindFields(const YAML::Node& map, const std::string& path,
                            const std::vector<Field>& fields) {
  std::vector<std::string> keys;
  for (const Field& f : fields) keys.push_back(f.key);
  if (!CheckMap(map, path, keys)) return false;
  for (const Field& f : fields) BindField(map, path, f);
  return true;
}

void YamlReader::BindField(const YAML::Node& map, const std::string& path, const Field& f) {
  const std::string field = Join(path, f.key);
  if (const YAML::Node v = map[f.key]) {
    f.bind(*this, v, field);
  } else if (f.required) {
    Error(map, field,
          "missing required field" + (f.required->empty() ? "" : " (" + *f.required + ")"));
  }
}

void YamlReader::BindNumber(const YAML::Node& map, const std::string& path, const char* key,
                            double* out, const std::string& expected,
                            const std::function<bool(double)>& ok) {
  BindField(map, path, NumberField(key, out, expected, ok));
}
void YamlReader::BindBool(const YAML::Node& map, const std::string& path, const char* key,
                          bool* out) {
  BindField(map, path, BoolField(key, out));
}
void YamlReader::BindString(const YAML::Node& map, const std::string& path, const char* key,
                            std::string* out, const std::string& expected) {
  BindField(map, path, StringField(key, out, expected));
}
void YamlReader::BindVector3(const YAML::Node& map, const std::string& path, const char* key,
                             Eigen::Vector3d* out, const std::string& expected) {
  BindField(map, path, Vector3Field(key, out, expected));
}
void YamlReader::BindPose(const YAML::Node& map, const std::string& path, const char* key,
                          Eigen::Isometry3d* out) {
  BindField(map, path, PoseField(key, out));
}

Field RenamedField(const char* old_key, Field f) {
  const std::string new_key = f.key;
  return {old_key, [f, new_key](YamlReader& r, const YAML::Node& v, const std::string& path) {
            r.Warning(v, path, "deprecated key; write '" + new_key + "' instead");
            f.bind(r, v, path);
          }};
}

Field RenamedField(const char* old_key, const std::vector<Field>& table, const char* new_key) {
  for (const Field& f : table)
    if (std::string(f.key) == new_key) return RenamedField(old_key, f);
  throw std::logic_error(std::string("RenamedField: no key '") + new_key + "' in the table");
}

std::vector<Field> WithoutFields(std::vector<Field> table, const std::vector<std::string>& keys) {
  table.erase(std::remove_if(table.begin(), table.end(),
                             [&](const Field& f) {
                               return std::find(keys.begin(), keys.end(), f.key) != keys.end();
                             }),
              table.end());
  return table;
}

Field NumberField(const char* key, double* out, std::string expected,
                  std::function<bool(double)> ok) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Number(v, path, expected, ok)) *out = *x;
          }};
}
Field BoolField(const char* key, bool* out) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Bool(v, path)) *out = *x;
          }};
}
Field StringField(const char* key, std::string* out, std::string expected) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.String(v, path, expected)) *out = *x;
          }};
}
Field Vector3Field(const char* key, Eigen::Vector3d* out, std::string expected) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Vector3(v, path, expected)) *out = *x;
          }};
}
Field VectorField(const char* key, Eigen::VectorXd* out, std::string expected, int exact_size) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Numbers(v, path, expected, {}, exact_size))
              *out = Eigen::Map<const Eigen::VectorXd>(x->data(),
                                                       static_cast<Eigen::Index>(x->size()));
          }};
}
Field PoseField(const char* key, Eigen::Isometry3d* out) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Pose(v, path)) *out = *x;
          }};
}

}  // namespace twincal::kinematics
