// SPDX-License-Identifier: MIT
// The one reader of every YAML input (scenarios, twin options, DH robots, bounds, corrected
// models). In the manner of Drake's DiagnosticPolicy it collects every problem as
// "FILE:LINE: FIELD.PATH: expected ..., got ..." (unknown keys with the nearest allowed key
// suggested) and throws them all at once as one YamlErrors from ThrowIfErrors(); warnings
// (deprecated keys) go to stderr at once. A section is bound from one table of Fields, so a
// new field of a section is one line:
//
//   YamlReader r(path);
//   const YAML::Node root = r.Parse(text);            // throws on bad syntax or duplicate keys
//   r.BindFields(root, "", {NumberField("dt", &o.dt, "a time step in s", kPositive),
//                           Required(BoolField("ard", &o.ard), "true or false")});
//   r.ThrowIfErrors();
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "twincal/kinematics/error.h"

namespace twincal::kinematics {

/// Levenshtein distance (for near-miss suggestions).
int EditDistance(const std::string& a, const std::string& b);

/// Every problem of one YAML input. what() lists them one per line in file order; the
/// ModelError parts (source, line, element, message) are the first problem's.
class YamlErrors : public ModelError {
 public:
  explicit YamlErrors(std::vector<ModelError> problems);  ///< at least one
  /// Each problem as "FILE:LINE: FIELD: message", in file order.
  const std::vector<std::string>& problems() const { return texts_; }
  const char* what() const noexcept override { return all_.c_str(); }

 private:
  std::vector<std::string> texts_;
  std::string all_;
};

/// What every number of one input must satisfy, whatever its field.
struct NumberLimits {
  /// |value| <= 10^max_exponent (a 1e300 m length squares to infinity).
  int max_exponent = 9;
  /// False: NaN and infinities pass, left to the options' IsValid (the twin's options).
  bool finite = true;
};

extern const std::function<bool(double)> kNonNegative;
extern const std::function<bool(double)> kPositive;

/// Collects problems with "SOURCE:LINE: PATH: " prefixes and reads typed values.
class YamlReader {
 public:
  /// One key of a section and how it is bound: the section's table lists each key once.
  /// `bind` gets the key's value and path and runs only when the key is present; an absent
  /// `required` key is an error "missing required field (REQUIRED)".
  struct Field {
    const char* key;
    std::function<void(YamlReader& r, const YAML::Node& value, const std::string& path)> bind;
    std::optional<std::string> required = std::nullopt;
  };

  explicit YamlReader(std::string source, NumberLimits limits = {})
      : source_(std::move(source)), limits_(limits) {}
  const std::string& source() const { return source_; }

  // Loading. Text that is not YAML and a key given twice in one mapping stop the reading
  // at once (nothing after can be trusted): they throw YamlErrors.
  /// YAML text (an empty text is a null node).
  YAML::Node Parse(const std::string& text);
  /// The file named source(); "SOURCE: cannot open the file" when it cannot be read.
  YAML::Node ParseFile() { return Parse(ReadFile(source_)); }
  /// The text of a file; throws YamlErrors "PATH: cannot open the file" when it cannot be read.
  static std::string ReadFile(const std::string& path);

  /// Throws every problem recorded so far as one YamlErrors (none: returns).
  void ThrowIfErrors() const;
  bool empty() const { return problems_.empty(); }
  size_t num_problems() const { return problems_.size(); }
  /// The problems in file order (stable: same-line problems keep their order).
  std::vector<std::string> Sorted() const;

  static int Line(const YAML::Node& n);
  void Error(int line, const std::string& path, const std::string& message);
  void Error(const YAML::Node& n, const std::string& path, const std::string& message) {
    Error(Line(n), path, message);
  }
  /// A problem an options struct's IsValid found in what was bound from `section` (read at
  /// `path`): `error` reads "FIELD: message", FIELD relative to the struct ("keep_out[1].size").
  /// Recorded as PATH.FIELD at the line of the deepest node along FIELD in `section`.
  void ErrorBelow(const YAML::Node& section, const std::string& path, const std::string& error);
  /// Prints "SOURCE:LINE: PATH: warning: MESSAGE" to stderr now (and keeps it in warnings()).
  void Warning(const YAML::Node& n, const std::string& path, const std::string& message);
  const std::vector<std::string>& warnings() const { return warnings_; }

  /// What a node holds, for "got ..." in messages.
  static std::string Describe(const YAML::Node& n);
  static std::string Nearest(const std::string& word, const std::vector<std::string>& allowed);
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  /// Unknown and non-name keys are errors, with the nearest allowed key suggested. False
  /// when `map` is not a mapping.
  bool CheckMap(const YAML::Node& map, const std::string& path,
                const std::vector<std::string>& allowed);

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
  /// {xyz: [m], rpy: [rad]}, both optional.
  std::optional<Eigen::Isometry3d> Pose(const YAML::Node& n, const std::string& path);

  /// CheckMap against the fields' keys, then every field bound in table order (BindField).
  /// False (and nothing bound) when `map` is not a mapping.
  bool BindFields(const YAML::Node& map, const std::string& path, const std::vector<Field>& fields);
  /// One field of `map` (path: the map's): bound when present; absent leaves its target as
  /// it is, or is an error when the field is required.
  void BindField(const YAML::Node& map, const std::string& path, const Field& f);

  // One optional field `key` of `map` without a table: BindField of the *Field below.
  void BindNumber(const YAML::Node& map, const std::string& path, const char* key, double* out,
                  const std::string& expected, const std::function<bool(double)>& ok = {});
  template <typename T>
  void BindInteger(const YAML::Node& map, const std::string& path, const char* key, T* out,
                   const std::string& expected, long long lo,
                   long long hi = std::numeric_limits<long long>::max());
  void BindBool(const YAML::Node& map, const std::string& path, const char* key, bool* out);
  void BindString(const YAML::Node& map, const std::string& path, const char* key, std::string* out,
                  const std::string& expected = "a string");
  void BindVector3(const YAML::Node& map, const std::string& path, const char* key,
                   Eigen::Vector3d* out, const std::string& expected);
  void BindPose(const YAML::Node& map, const std::string& path, const char* key,
                Eigen::Isometry3d* out);
  template <typename T>
  void BindEnum(const YAML::Node& map, const std::string& path, const char* key,
                const std::vector<std::pair<std::string, T>>& table, T* out);

 private:
  void CheckNoDuplicateKeys(const YAML::Node& root);

  std::string source_;
  NumberLimits limits_;
  std::vector<std::pair<int, ModelError>> problems_;
  std::vector<std::string> warnings_;
};

using Field = YamlReader::Field;

// Table entries for YamlReader::BindFields: the key once, the target and what is expected.
/// A field that must be given; `what` says what it holds ("a length in m").
inline Field Required(Field f, std::string what) {
  f.required = std::move(what);
  return f;
}
/// A key allowed in the mapping whose value the caller reads itself (after the table).
inline Field ReadElsewhere(const char* key) {
  return {key, [](YamlReader&, const YAML::Node&, const std::string&) {}};
}
/// `old_key`, an earlier name of f's key, still read into f's target with a warning naming
/// the new key. List it before f: when both are given, the new key wins.
Field RenamedField(const char* old_key, Field f);
/// RenamedField of the entry `new_key` of `table` (a table another module exports). Throws
/// std::logic_error when the table has no such key.
Field RenamedField(const char* old_key, const std::vector<Field>& table, const char* new_key);
/// `table` without its entries named in `keys` (a section that reads those keys elsewhere).
std::vector<Field> WithoutFields(std::vector<Field> table, const std::vector<std::string>& keys);
/// A field bound by `bind(reader, value, path)`.
inline Field CustomField(
    const char* key,
    std::function<void(YamlReader& r, const YAML::Node& value, const std::string& path)> bind) {
  return {key, std::move(bind)};
}
Field NumberField(const char* key, double* out, std::string expected,
                  std::function<bool(double)> ok = {});
template <typename T>
Field IntegerField(const char* key, T* out, std::string expected, long long lo,
                   long long hi = std::numeric_limits<long long>::max()) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (auto x = r.Integer(v, path, expected, lo, hi)) *out = static_cast<T>(*x);
          }};
}
Field BoolField(const char* key, bool* out);
Field StringField(const char* key, std::string* out, std::string expected = "a string");
Field Vector3Field(const char* key, Eigen::Vector3d* out, std::string expected);
/// A list of numbers (each `expected`), of exact_size entries when >= 0.
Field VectorField(const char* key, Eigen::VectorXd* out, std::string expected, int exact_size = -1);
Field PoseField(const char* key, Eigen::Isometry3d* out);
/// `table`: the allowed names (in the order the message lists them) and their values.
template <typename T>
Field EnumField(const char* key, std::vector<std::pair<std::string, T>> table, T* out) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            std::vector<std::string> names;
            for (const auto& entry : table) names.push_back(entry.first);
            const auto name = r.Enum(v, path, names);
            if (!name) return;
            for (const auto& entry : table)
              if (entry.first == *name) *out = entry.second;
          }};
}
/// A list of `expected` ("links"), each entry bound by bind_item(reader, entry, path, i,
/// &item) into a default T and appended to *out.
template <typename T>
Field ListField(const char* key, std::vector<T>* out, std::string expected,
                std::function<void(YamlReader& r, const YAML::Node& entry, const std::string& path,
                                   size_t i, T* item)>
                    bind_item) {
  return {key, [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
            if (!v.IsSequence()) {
              r.Error(v, path, "expected a list of " + expected + ", got " + r.Describe(v));
              return;
            }
            for (size_t i = 0; i < v.size(); ++i) {
              T item{};
              bind_item(r, v[i], YamlReader::Index(path, i), i, &item);
              out->push_back(std::move(item));
            }
          }};
}
/// A sub-section: the mapping under `key` bound from `fields`.
inline Field SectionField(const char* key, std::vector<Field> fields) {
  return {key,
          [fields = std::move(fields)](YamlReader& r, const YAML::Node& v,
                                       const std::string& path) { r.BindFields(v, path, fields); }};
}

template <typename T>
void YamlReader::BindInteger(const YAML::Node& map, const std::string& path, const char* key,
                             T* out, const std::string& expected, long long lo, long long hi) {
  BindField(map, path, IntegerField(key, out, expected, lo, hi));
}
template <typename T>
void YamlReader::BindEnum(const YAML::Node& map, const std::string& path, const char* key,
                          const std::vector<std::pair<std::string, T>>& table, T* out) {
  BindField(map, path, EnumField(key, table, out));
}

}  // namespace twincal::kinematics
