// SPDX-License-Identifier: MIT
#include "scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "run_limits.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/seed_mixing.h"
#include "twincal/kinematics/yaml_diagnostics.h"
#include "twincal/twin/twin_options.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

// Whether a file named in the scenario exists; false (not an exception) for a name the
// file system cannot even look up (a component past NAME_MAX, a loop of links).
bool Exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec) && !ec;
}

std::string JoinProblems(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p;
  return s;
}

// What a node holds, for "got ..." in messages.
std::string Describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "\"" + n.Scalar() + "\"";
}

// Largest |value| of any scenario number (docs/scenarios.md): far beyond any arm, noise,
// mass or stiffness, far below where squares overflow.
constexpr double kMaxMagnitude = 1e9;

// Collects problems with file:line: path prefixes and reads typed values.
class Checker {
 public:
  explicit Checker(std::string source) : source_(std::move(source)) {}

  int Line(const YAML::Node& n) const {
    if (!n.IsDefined()) return 0;
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? m.line + 1 : 0;
  }

  void Error(int line, const std::string& path, const std::string& message) {
    std::string s = source_;
    if (line > 0) s += ":" + std::to_string(line);
    s += ": ";
    if (!path.empty()) s += path + ": ";
    problems_.push_back({line, s + message});
  }
  void Error(const YAML::Node& n, const std::string& path, const std::string& message) {
    Error(Line(n), path, message);
  }

  // Unknown keys are errors, with the nearest allowed key suggested.
  bool CheckMap(const YAML::Node& map, const std::string& path,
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

  static std::string Nearest(const std::string& word, const std::vector<std::string>& allowed) {
    std::string best;
    int best_d = std::numeric_limits<int>::max();
    for (const auto& a : allowed) {
      const int d = EditDistance(word, a);
      if (d < best_d) best_d = d, best = a;
    }
    const int limit = std::max<int>(2, static_cast<int>(word.size()) / 4);
    return best_d <= limit ? best : "";
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  std::optional<double> Number(const YAML::Node& n, const std::string& path,
                               const std::string& expected,
                               const std::function<bool(double)>& ok = {}) {
    double v = 0;
    bool parsed = n.IsScalar();
    if (parsed) {
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        parsed = false;
      }
    }
    if (!parsed || !std::isfinite(v) || (ok && !ok(v))) {
      Error(n, path, "expected " + expected + ", got " + Describe(n));
      return std::nullopt;
    }
    if (std::abs(v) > kMaxMagnitude) {  // e.g. a DH error of 1e300 m squares to infinity
      Error(n, path, "expected " + expected + " of magnitude at most 1e9, got " + Describe(n));
      return std::nullopt;
    }
    return v;
  }

  std::optional<long long> Integer(const YAML::Node& n, const std::string& path,
                                   const std::string& expected, long long lo,
                                   long long hi = std::numeric_limits<long long>::max()) {
    long long v = 0;
    bool parsed = n.IsScalar();
    if (parsed) {
      try {
        v = n.as<long long>();
      } catch (const YAML::Exception&) {
        parsed = false;
      }
    }
    if (!parsed || v < lo || v > hi) {
      Error(n, path, "expected " + expected + ", got " + Describe(n));
      return std::nullopt;
    }
    return v;
  }

  std::optional<bool> Bool(const YAML::Node& n, const std::string& path) {
    bool v = false;
    bool parsed = n.IsScalar();
    if (parsed) {
      try {
        v = n.as<bool>();
      } catch (const YAML::Exception&) {
        parsed = false;
      }
    }
    if (!parsed) {
      Error(n, path, "expected true or false, got " + Describe(n));
      return std::nullopt;
    }
    return v;
  }

  std::optional<std::string> String(const YAML::Node& n, const std::string& path,
                                    const std::string& expected = "a string") {
    if (!n.IsScalar()) {
      Error(n, path, "expected " + expected + ", got " + Describe(n));
      return std::nullopt;
    }
    return n.Scalar();
  }

  std::optional<std::string> Enum(const YAML::Node& n, const std::string& path,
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

  // A list of numbers (or one number when `allow_scalar`, returned as a list of one).
  std::optional<std::vector<double>> Numbers(const YAML::Node& n, const std::string& path,
                                             const std::string& expected,
                                             const std::function<bool(double)>& ok = {},
                                             int exact_size = -1) {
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

  std::optional<Eigen::Vector3d> Vector3(const YAML::Node& n, const std::string& path,
                                         const std::string& expected) {
    auto v = Numbers(n, path, expected, {}, 3);
    if (!v) return std::nullopt;
    return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  }

  // {xyz: [m], rpy: [rad]}
  std::optional<Eigen::Isometry3d> Pose(const YAML::Node& n, const std::string& path) {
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

  bool empty() const { return problems_.empty(); }
  /// The problems in file order (stable: same-line problems keep their order).
  std::vector<std::string> Sorted() const {
    std::vector<std::pair<int, std::string>> p = problems_;
    std::stable_sort(p.begin(), p.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<std::string> out;
    for (auto& [line, text] : p) out.push_back(std::move(text));
    return out;
  }

 private:
  std::string source_;
  std::vector<std::pair<int, std::string>> problems_;
};

const std::function<bool(double)> kNonNegative = [](double v) { return v >= 0; };
const std::function<bool(double)> kPositive = [](double v) { return v > 0; };

// A per-joint list whose length is checked once the robot is known.
struct JointListCheck {
  std::string path;
  int line = 0;
  size_t size = 0;
};

const std::vector<std::string>& KnownStrategies() { return calib::StrategyNames(); }

}  // namespace

ScenarioError::ScenarioError(std::vector<std::string> problems)
    : std::invalid_argument(JoinProblems(problems)), problems_(std::move(problems)) {}

bool DistortionSpec::NeedsDynamics() const {
  const bool bending_on =
      bending.enabled && std::any_of(bending.stiffness.begin(), bending.stiffness.end(),
                                     [](double k) { return k > 0; });
  const bool backlash_on =
      std::any_of(backlash.begin(), backlash.end(), [](double b) { return b > 0; });
  return bending_on || backlash_on || payload.mass > 0;
}

std::uint64_t Scenario::DistortionSeed() const { return kinematics::MixSeed(seed ^ 0x1001); }
std::uint64_t Scenario::SensorSeed() const { return kinematics::MixSeed(seed ^ 0x2002); }
std::uint64_t Scenario::PoolSeed() const { return kinematics::MixSeed(seed ^ 0x3003); }
std::uint64_t Scenario::TestSetSeed() const {
  return test_set.seed != 0 ? test_set.seed : kinematics::MixSeed(seed ^ 0x4004);
}
std::uint64_t Scenario::StrategySeed() const { return kinematics::MixSeed(seed ^ 0x5005); }
std::uint64_t Scenario::HyperparameterSeed() const { return kinematics::MixSeed(seed ^ 0x6006); }

void Scenario::ApplySeeds() {
  calibrator.pool.seed = PoolSeed();
  calibrator.residual.fit.seed = HyperparameterSeed();
  strategy.seed = StrategySeed();
}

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

std::string HashHex(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Scenario LoadScenario(const std::string& path, bool check_robot) {
  std::ifstream in(path);
  if (!in) throw ScenarioError({path + ": cannot read the scenario file"});
  std::stringstream ss;
  ss << in.rdbuf();
  const fs::path p = fs::absolute(path);
  Scenario s =
      LoadScenarioString(ss.str(), p.filename().string(), p.parent_path().string(), check_robot);
  s.path = p.string();
  return s;
}

Scenario LoadScenarioString(const std::string& text, const std::string& source_name,
                            const std::string& base_dir, bool check_robot) {
  Checker c(source_name);
  Scenario s;
  s.text = text;
  s.path = source_name;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(
        {source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg});
  } catch (const YAML::Exception& e) {
    throw ScenarioError(
        {source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg});
  }
  if (!root.IsMap()) throw ScenarioError({source_name + ": expected a mapping at the top"});
  try {
    kinematics::CheckNoDuplicateKeys(root, source_name);
  } catch (const kinematics::ModelError& e) {
    throw ScenarioError({e.what()});
  }

  auto resolve = [&](const std::string& f) {
    fs::path fp(f);
    if (fp.is_relative() && !base_dir.empty()) fp = fs::path(base_dir) / fp;
    return fp.lexically_normal().string();
  };

  c.CheckMap(root, "",
             {"name", "description", "robot", "simulator", "source", "distortions", "sensor",
              "environment", "calibrator", "strategy", "budget", "test_set", "seed"});
  std::vector<JointListCheck> joint_lists;
  auto joint_list = [&](const YAML::Node& n, const std::string& path, size_t size) {
    joint_lists.push_back({path, c.Line(n), size});
  };

  // ---- name, seed, budget, simulator
  if (root["name"]) {
    if (auto v = c.String(root["name"], "name")) s.name = *v;
  } else {
    c.Error(1, "name", "required (a short name for the scenario)");
  }
  if (root["description"]) {
    if (auto v = c.String(root["description"], "description")) s.description = *v;
  }
  if (root["seed"]) {
    if (auto v = c.Integer(root["seed"], "seed", "a positive integer", 1)) s.seed = *v;
  }
  if (root["budget"]) {
    if (auto v =
            c.Integer(root["budget"], "budget", "a positive number of measurements", 1, kMaxBudget))
      s.calibrator.budget = static_cast<int>(*v);
  } else {
    c.Error(1, "budget", "required (the number of measurements)");
  }
  if (root["simulator"]) {
    if (auto v = c.Enum(root["simulator"], "simulator", {"bullet", "kinematic"})) s.simulator = *v;
  }
  if (root["source"]) {
    if (auto v = c.Enum(root["source"], "source", {"simulator", "external"}))
      s.external = *v == "external";
  }

  // ---- robot
  const YAML::Node robot = root["robot"];
  if (!robot) {
    c.Error(1, "robot", "required (robot.file: a URDF or DH YAML file)");
  } else if (c.CheckMap(robot, "robot",
                        {"file", "base_link", "tool_link", "package_path", "require_meshes"})) {
    if (!robot["file"]) {
      c.Error(robot, "robot.file", "required (a URDF or DH YAML file)");
    } else if (auto v = c.String(robot["file"], "robot.file", "a file name")) {
      s.robot_file = resolve(*v);
      if (!Exists(s.robot_file))
        c.Error(robot["file"], "robot.file", "no such file: " + s.robot_file);
    }
    if (robot["base_link"]) {
      if (auto v = c.String(robot["base_link"], "robot.base_link")) s.load.base_link = *v;
    }
    if (robot["tool_link"]) {
      if (auto v = c.String(robot["tool_link"], "robot.tool_link")) s.load.tool_link = *v;
    }
    if (const YAML::Node pp = robot["package_path"]) {
      if (pp.IsScalar()) {
        s.load.package_path.push_back(resolve(pp.Scalar()));
      } else if (pp.IsSequence()) {
        for (size_t i = 0; i < pp.size(); ++i) {
          if (auto v = c.String(pp[i], c.Index("robot.package_path", i), "a folder"))
            s.load.package_path.push_back(resolve(*v));
        }
      } else {
        c.Error(pp, "robot.package_path",
                "expected a folder or a list of folders, got " + Describe(pp));
      }
    }
    if (robot["require_meshes"]) {
      if (auto v = c.Bool(robot["require_meshes"], "robot.require_meshes"))
        s.load.require_meshes = *v;
    }
  }

  // ---- distortions
  if (const YAML::Node d = root["distortions"]) {
    if (c.CheckMap(d, "distortions",
                   {"geometric", "encoder_offsets", "bending", "backlash", "payload"})) {
      if (const YAML::Node g = d["geometric"]) {
        const std::string gp = "distortions.geometric";
        if (c.CheckMap(g, gp, {"bounds", "scale", "values"})) {
          if (g["bounds"] && g["values"]) {
            c.Error(g, gp, "give either bounds (random errors) or values, not both");
          } else if (g["bounds"]) {
            s.distortions.geometric.mode = GeometricDistortion::Mode::kRandom;
            if (auto v = c.String(g["bounds"], gp + ".bounds", "a bounds file")) {
              s.distortions.geometric.bounds_file = resolve(*v);
              if (!Exists(s.distortions.geometric.bounds_file))
                c.Error(g["bounds"], gp + ".bounds",
                        "no such file: " + s.distortions.geometric.bounds_file);
            }
          } else if (const YAML::Node vals = g["values"]) {
            s.distortions.geometric.mode = GeometricDistortion::Mode::kValues;
            if (!vals.IsSequence()) {
              c.Error(vals, gp + ".values",
                      "expected a list of {d, a, alpha, theta}, got " + Describe(vals));
            } else {
              joint_list(vals, gp + ".values", vals.size());
              for (size_t i = 0; i < vals.size(); ++i) {
                const std::string ip = c.Index(gp + ".values", i);
                Eigen::Vector4d delta = Eigen::Vector4d::Zero();
                if (c.CheckMap(vals[i], ip, {"d", "a", "alpha", "theta"})) {
                  const char* keys[] = {"d", "a", "alpha", "theta"};
                  const char* units[] = {"a length in m", "a length in m", "an angle in rad",
                                         "an angle in rad"};
                  for (int k = 0; k < 4; ++k) {
                    if (vals[i][keys[k]]) {
                      if (auto v = c.Number(vals[i][keys[k]], ip + "." + keys[k], units[k]))
                        delta[k] = *v;
                    }
                  }
                }
                s.distortions.geometric.values.push_back(delta);
              }
            }
          } else {
            c.Error(g, gp, "expected bounds (a bounds file) or values");
          }
          if (g["scale"]) {
            if (g["values"]) c.Error(g["scale"], gp + ".scale", "only used with bounds");
            if (auto v = c.Number(g["scale"], gp + ".scale", "a non-negative factor", kNonNegative))
              s.distortions.geometric.scale = *v;
          }
        }
      }
      if (const YAML::Node e = d["encoder_offsets"]) {
        if (auto v = c.Numbers(e, "distortions.encoder_offsets", "an angle in rad")) {
          s.distortions.encoder_offsets = *v;
          joint_list(e, "distortions.encoder_offsets", v->size());
        }
      }
      if (const YAML::Node b = d["bending"]) {
        const std::string bp = "distortions.bending";
        if (c.CheckMap(b, bp, {"stiffness", "segments"})) {
          s.distortions.bending.enabled = true;
          if (!b["stiffness"]) {
            c.Error(b, bp + ".stiffness", "required (N m/rad per link)");
          } else if (auto v = c.Numbers(b["stiffness"], bp + ".stiffness",
                                        "a non-negative stiffness in N m/rad", kNonNegative)) {
            s.distortions.bending.stiffness = *v;
            joint_list(b["stiffness"], bp + ".stiffness", v->size());
          }
          if (b["segments"]) {
            if (auto v = c.Integer(b["segments"], bp + ".segments", "1 or 2", 1, 2))
              s.distortions.bending.segments = static_cast<int>(*v);
          }
        }
      }
      if (const YAML::Node b = d["backlash"]) {
        const std::string bp = "distortions.backlash";
        if (c.CheckMap(b, bp, {"joints"})) {
          if (!b["joints"]) {
            c.Error(b, bp + ".joints", "required (total play per joint in rad)");
          } else if (auto v = c.Numbers(
                         b["joints"], bp + ".joints", "an angle in [0, 0.5) rad (the twin's range)",
                         [](double x) { return x >= 0 && x < twin::kMaxBacklashWidth; })) {
            s.distortions.backlash = *v;
            joint_list(b["joints"], bp + ".joints", v->size());
          }
        }
      }
      if (const YAML::Node pl = d["payload"]) {
        const std::string pp = "distortions.payload";
        if (c.CheckMap(pl, pp, {"mass", "com"})) {
          if (pl["mass"]) {
            if (auto v =
                    c.Number(pl["mass"], pp + ".mass", "a non-negative mass in kg", kNonNegative))
              s.distortions.payload.mass = *v;
          }
          if (pl["com"]) {
            if (auto v = c.Vector3(pl["com"], pp + ".com", "a position in m"))
              s.distortions.payload.p_tool_com = *v;
          }
        }
      }
    }
  }

  // ---- sensor
  if (const YAML::Node se = root["sensor"]) {
    if (c.CheckMap(se, "sensor",
                   {"type", "position_noise", "rotation_noise", "X_meas_base", "X_tool_marker"})) {
      if (se["type"]) {
        if (auto v = c.Enum(se["type"], "sensor.type", {"pose", "position"}))
          s.sensor.position_only = *v == "position";
      }
      if (se["position_noise"]) {
        if (auto v = c.Number(se["position_noise"], "sensor.position_noise",
                              "a non-negative standard deviation in m", kNonNegative))
          s.sensor.position_noise = *v;
      }
      if (se["rotation_noise"]) {
        if (auto v = c.Number(se["rotation_noise"], "sensor.rotation_noise",
                              "a non-negative standard deviation in rad", kNonNegative))
          s.sensor.rotation_noise = *v;
      }
      if (se["X_meas_base"]) {
        if (auto v = c.Pose(se["X_meas_base"], "sensor.X_meas_base")) s.sensor.X_meas_base = *v;
      }
      if (se["X_tool_marker"]) {
        if (auto v = c.Pose(se["X_tool_marker"], "sensor.X_tool_marker"))
          s.sensor.X_tool_marker = *v;
      }
    }
  }

  // ---- environment
  if (const YAML::Node en = root["environment"]) {
    if (c.CheckMap(en, "environment", {"ground_height", "clearance", "keep_out", "gravity"})) {
      if (en["ground_height"] && !en["ground_height"].IsNull()) {
        if (auto v = c.Number(en["ground_height"], "environment.ground_height",
                              "a height in m (or null for no ground)"))
          s.environment.ground_height = *v;
      }
      if (en["clearance"]) {
        if (auto v = c.Number(en["clearance"], "environment.clearance",
                              "a non-negative distance in m", kNonNegative))
          s.environment.clearance = *v;
      }
      if (en["gravity"]) {
        if (auto v = c.Vector3(en["gravity"], "environment.gravity", "an acceleration in m/s^2"))
          s.environment.gravity = *v;
      }
      if (const YAML::Node ko = en["keep_out"]) {
        if (!ko.IsSequence()) {
          c.Error(ko, "environment.keep_out",
                  "expected a list of {min, max} boxes, got " + Describe(ko));
        } else {
          for (size_t i = 0; i < ko.size(); ++i) {
            const std::string ip = c.Index("environment.keep_out", i);
            if (!c.CheckMap(ko[i], ip, {"min", "max"})) continue;
            KeepOutBox box;
            bool ok = true;
            for (const char* k : {"min", "max"}) {
              if (!ko[i][k]) {
                c.Error(ko[i], ip + "." + k, "required (corner in m, base frame)");
                ok = false;
              } else if (auto v = c.Vector3(ko[i][k], ip + "." + k, "a position in m")) {
                (std::string(k) == "min" ? box.min : box.max) = *v;
              } else {
                ok = false;
              }
            }
            if (ok && !(box.min.array() < box.max.array()).all())
              c.Error(ko[i], ip, "expected min < max on every axis");
            s.environment.keep_out.push_back(box);
          }
        }
      }
    }
  }

  // ---- calibrator
  if (const YAML::Node ca = root["calibrator"]) {
    const std::string cp = "calibrator";
    if (c.CheckMap(ca, cp,
                   {"model",
                    "outputs",
                    "kernel",
                    "ard",
                    "shared_kernel",
                    "refit_every",
                    "refit_until",
                    "parametric_every",
                    "hyperparameter_starts",
                    "initial_lengthscale",
                    "lengthscale_bounds",
                    "initial_noise_std",
                    "stop_position_rms",
                    "metrics_every",
                    "pool",
                    "estimate_encoder_offsets",
                    "estimate_tracker_frame",
                    "estimate_marker",
                    "full_posterior",
                    "huber_delta",
                    "parametric_method",
                    "physics",
                    "priors",
                    "payload_guess"})) {
      auto& o = s.calibrator;
      if (ca["model"]) {
        if (auto v = c.Enum(ca["model"], cp + ".model", {"nonparametric", "hybrid", "parametric"}))
          o.model = *v == "hybrid"       ? calib::ModelKind::kHybrid
                    : *v == "parametric" ? calib::ModelKind::kParametric
                                         : calib::ModelKind::kNonparametric;
      }
      if (ca["outputs"]) {
        if (auto v = c.Enum(ca["outputs"], cp + ".outputs",
                            {"position-rotation", "position-quaternion", "position"}))
          o.residual.outputs = *v == "position" ? calib::ResidualOutputs::kPosition
                               : *v == "position-quaternion"
                                   ? calib::ResidualOutputs::kPositionQuaternion
                                   : calib::ResidualOutputs::kPositionRotation;
      }
      if (ca["kernel"]) {
        if (auto v = c.Enum(ca["kernel"], cp + ".kernel", {"se", "matern52"}))
          o.residual.kernel = *v == "matern52" ? calib::KernelType::kMatern52
                                               : calib::KernelType::kSquaredExponential;
      }
      if (ca["ard"]) {
        if (auto v = c.Bool(ca["ard"], cp + ".ard")) o.residual.ard = *v;
      }
      if (ca["parametric_method"]) {
        if (auto v = c.Enum(ca["parametric_method"], cp + ".parametric_method",
                            {"nonlinear", "linearized"}))
          o.parametric.method = *v == "linearized"
                                    ? calib::ParametricStepOptions::Method::kLinearized
                                    : calib::ParametricStepOptions::Method::kNonlinear;
      }
      if (ca["estimate_encoder_offsets"]) {
        if (auto v = c.Bool(ca["estimate_encoder_offsets"], cp + ".estimate_encoder_offsets"))
          o.parametric.estimate_encoder_offsets = *v;
      }
      if (ca["estimate_tracker_frame"]) {
        if (auto v = c.Bool(ca["estimate_tracker_frame"], cp + ".estimate_tracker_frame"))
          o.parametric.estimate_X_meas_base = *v;
      }
      if (ca["full_posterior"]) {
        if (auto v = c.Bool(ca["full_posterior"], cp + ".full_posterior"))
          o.select_on_full_posterior = *v;
      }
      if (ca["estimate_marker"]) {
        if (auto v = c.Bool(ca["estimate_marker"], cp + ".estimate_marker"))
          o.parametric.estimate_p_tool_marker = *v;
      }
      if (ca["huber_delta"]) {
        if (auto v = c.Number(ca["huber_delta"], cp + ".huber_delta",
                              "a non-negative Huber scale (whitened units, 0: squared loss)",
                              [](double v) { return v >= 0; }))
          o.parametric.huber_delta = *v;
      }
      if (const YAML::Node ph = ca["physics"]) {
        const std::string pp = cp + ".physics";
        if (!ph.IsSequence()) {
          c.Error(ph, pp, "expected a list of physical terms, e.g. [link_bending, backlash]");
        } else {
          for (size_t i = 0; i < ph.size(); ++i) {
            const auto v = c.Enum(ph[i], pp + "[" + std::to_string(i) + "]",
                                  {"joint_compliance", "link_bending", "payload", "backlash"});
            if (!v) continue;
            calib::PhysicalTerms& t = o.parametric.physics;
            (*v == "joint_compliance" ? t.joint_compliance
             : *v == "link_bending"   ? t.link_bending
             : *v == "payload"        ? t.payload
                                      : t.backlash) = true;
          }
        }
      }
      if (const YAML::Node pr = ca["priors"]) {
        const std::string pp = cp + ".priors";
        auto& po = o.parametric.priors;
        const std::pair<const char*, double*> sigmas[] = {
            {"length", &po.length_m},
            {"angle", &po.angle_rad},
            {"encoder_offset", &po.encoder_offset_rad},
            {"tracker_position", &po.tracker_position_m},
            {"tracker_rotation", &po.tracker_rotation_rad},
            {"marker", &po.marker_m},
            {"compliance", &po.compliance},
            {"payload_mass", &po.payload_mass_kg},
            {"payload_moment", &po.payload_moment_kgm},
            {"backlash", &po.backlash_rad}};
        std::vector<std::string> keys = {"enabled", "bounds"};
        for (const auto& [key, out] : sigmas) keys.push_back(key);
        if (c.CheckMap(pr, pp, keys)) {
          if (pr["enabled"]) {
            if (auto v = c.Bool(pr["enabled"], pp + ".enabled")) o.parametric.use_priors = *v;
          }
          for (const auto& [key, out] : sigmas) {
            if (!pr[key]) continue;
            if (auto v = c.Number(pr[key], pp + "." + key,
                                  "a positive standard deviation (SI units)", kPositive))
              *out = *v;
          }
          if (pr["bounds"]) {
            if (auto v = c.String(pr["bounds"], pp + ".bounds", "a bounds file path")) {
              o.parametric.prior_bounds_file = resolve(*v);
              if (!Exists(o.parametric.prior_bounds_file))
                c.Error(pr["bounds"], pp + ".bounds",
                        "no such file: " + o.parametric.prior_bounds_file);
            }
          }
        }
      }
      if (const YAML::Node pg = ca["payload_guess"]) {
        const std::string pp = cp + ".payload_guess";
        if (c.CheckMap(pg, pp, {"mass", "com"})) {
          if (pg["mass"]) {
            if (auto v =
                    c.Number(pg["mass"], pp + ".mass", "a non-negative mass in kg", kNonNegative))
              o.parametric.payload_guess_mass = *v;
          }
          if (pg["com"]) {
            if (auto v = c.Vector3(pg["com"], pp + ".com", "a position in m (tool frame)"))
              o.parametric.payload_guess_p_tool_com = *v;
          }
        }
      }
      if (ca["shared_kernel"]) {
        if (auto v = c.Bool(ca["shared_kernel"], cp + ".shared_kernel"))
          o.residual.gp.shared_kernel = *v;
      }
      auto period = [&](const char* key, int* out) {
        if (!ca[key]) return;
        if (auto v = c.Integer(ca[key], cp + "." + key, "a non-negative number of measurements", 0,
                               1000000))
          *out = static_cast<int>(*v);
      };
      period("refit_every", &o.refit_every);
      period("refit_until", &o.refit_until);
      period("parametric_every", &o.parametric_every);
      if (ca["metrics_every"]) {
        if (auto v = c.Integer(ca["metrics_every"], cp + ".metrics_every",
                               "a positive number of measurements", 1, 1000000))
          o.metrics_every = static_cast<int>(*v);
      }
      if (ca["hyperparameter_starts"]) {
        if (auto v = c.Integer(ca["hyperparameter_starts"], cp + ".hyperparameter_starts",
                               "a positive number of starts", 1, 100))
          o.residual.fit.num_starts = static_cast<int>(*v);
      }
      if (ca["initial_lengthscale"]) {
        if (auto v = c.Number(ca["initial_lengthscale"], cp + ".initial_lengthscale",
                              "a positive lengthscale in rad", kPositive))
          o.residual.initial_lengthscale = *v;
      }
      if (ca["lengthscale_bounds"]) {
        const std::string path = cp + ".lengthscale_bounds";
        if (auto v = c.Numbers(ca["lengthscale_bounds"], path, "a positive lengthscale in rad",
                               kPositive, 2)) {
          if ((*v)[0] > (*v)[1]) {
            std::ostringstream got;
            got << "expected [min, max] with min <= max, got [" << (*v)[0] << ", " << (*v)[1]
                << "]";
            c.Error(ca["lengthscale_bounds"], path, got.str());
          } else {
            o.residual.fit.bounds.lengthscale_min = (*v)[0];
            o.residual.fit.bounds.lengthscale_max = (*v)[1];
          }
        }
      }
      if (ca["initial_noise_std"]) {
        if (auto v = c.Number(ca["initial_noise_std"], cp + ".initial_noise_std",
                              "a positive standard deviation (normalised units)", kPositive))
          o.residual.initial_noise_std = *v;
      }
      if (ca["stop_position_rms"]) {
        if (auto v = c.Number(ca["stop_position_rms"], cp + ".stop_position_rms",
                              "a non-negative position error in m", kNonNegative))
          o.stop_position_rms = *v;
      }
      if (const YAML::Node pool = ca["pool"]) {
        if (c.CheckMap(pool, cp + ".pool", {"size", "range_fraction", "refine"})) {
          if (pool["size"]) {
            if (auto v = c.Integer(pool["size"], cp + ".pool.size",
                                   "a positive number of candidates", 1, kMaxPoolSize))
              o.pool.size = static_cast<int>(*v);
          }
          if (pool["range_fraction"]) {
            if (auto v = c.Number(pool["range_fraction"], cp + ".pool.range_fraction",
                                  "a fraction in (0, 1]", [](double x) { return x > 0 && x <= 1; }))
              o.pool.range_fraction = *v;
          }
          if (const YAML::Node rf = pool["refine"]) {
            const std::string rp = cp + ".pool.refine";
            auto& r = o.pool.refine;
            if (rf.IsScalar()) {
              if (auto v = c.Bool(rf, rp)) r.enabled = *v;
            } else if (c.CheckMap(rf, rp, {"enabled", "centers", "per_center", "radius"})) {
              r.enabled = true;
              if (rf["enabled"]) {
                if (auto v = c.Bool(rf["enabled"], rp + ".enabled")) r.enabled = *v;
              }
              if (rf["centers"]) {
                if (auto v =
                        c.Integer(rf["centers"], rp + ".centers",
                                  "a positive number of candidates refined per round", 1, 100000))
                  r.centers = static_cast<int>(*v);
              }
              if (rf["per_center"]) {
                if (auto v = c.Integer(rf["per_center"], rp + ".per_center",
                                       "a positive number of perturbations per centre", 1, 100000))
                  r.per_center = static_cast<int>(*v);
              }
              if (rf["radius"]) {
                if (auto v = c.Number(rf["radius"], rp + ".radius",
                                      "a fraction of each joint's pool range in (0, 1]",
                                      [](double x) { return x > 0 && x <= 1; }))
                  r.radius = *v;
              }
            }
          }
        }
      }
    }
  }

  // ---- strategy
  if (const YAML::Node st = root["strategy"]) {
    const std::string sp = "strategy";
    if (c.CheckMap(st, sp,
                   {"name", "batch_size", "beta", "mean_term", "ei_xi", "d_optimal_initial",
                    "d_optimal_dh", "ivr"})) {
      auto& o = s.strategy;
      if (st["name"]) {
        if (auto v = c.Enum(st["name"], sp + ".name", KnownStrategies())) o.name = *v;
      }
      if (st["batch_size"]) {
        if (auto v = c.Integer(st["batch_size"], sp + ".batch_size",
                               "a positive number of poses per round", 1, 10000))
          s.calibrator.batch_size = static_cast<int>(*v);
      }
      if (st["mean_term"]) {
        if (auto v = c.Enum(st["mean_term"], sp + ".mean_term", {"absolute", "literal", "none"}))
          o.mean_term = *v == "literal" ? calib::UcbMeanTerm::kLiteral
                        : *v == "none"  ? calib::UcbMeanTerm::kNone
                                        : calib::UcbMeanTerm::kAbsolute;
      }
      if (st["ei_xi"]) {
        if (auto v = c.Number(st["ei_xi"], sp + ".ei_xi", "a non-negative margin", kNonNegative))
          o.ei_xi = *v;
      }
      if (st["d_optimal_initial"]) {
        if (auto v = c.Integer(st["d_optimal_initial"], sp + ".d_optimal_initial",
                               "a non-negative number of poses", 0, 1000000))
          o.d_optimal_initial = static_cast<int>(*v);
      }
      if (st["d_optimal_dh"]) {
        if (auto v = c.Bool(st["d_optimal_dh"], sp + ".d_optimal_dh")) o.d_optimal_dh = *v;
      }
      if (const YAML::Node iv = st["ivr"]) {
        const std::string ip = sp + ".ivr";
        if (c.CheckMap(iv, ip, {"reference_size", "box", "configurations"})) {
          if (iv["reference_size"]) {
            if (auto v = c.Integer(iv["reference_size"], ip + ".reference_size",
                                   "a number of reference configurations", 1, 65536))
              o.ivr.reference_size = static_cast<int>(*v);
          }
          if (iv["box"] && iv["configurations"])
            c.Error(iv["configurations"], ip + ".configurations",
                    "give either box or configurations, not both");
          if (const YAML::Node bx = iv["box"]) {
            const std::string bp = ip + ".box";
            if (c.CheckMap(bx, bp, {"min", "max"})) {
              std::optional<std::vector<double>> lo, hi;
              for (const char* key : {"min", "max"}) {
                if (!bx[key]) {
                  c.Error(bx, bp + "." + key, "required (a joint value in rad per joint)");
                  continue;
                }
                auto v = c.Numbers(bx[key], bp + "." + key, "a joint value in rad");
                if (v) joint_list(bx[key], bp + "." + key, v->size());
                (std::string(key) == "min" ? lo : hi) = v;
              }
              if (lo && hi && lo->size() == hi->size()) {
                o.ivr.box.resize(static_cast<Eigen::Index>(lo->size()), 2);
                for (size_t i = 0; i < lo->size(); ++i) {
                  if ((*lo)[i] > (*hi)[i])
                    c.Error(bx["max"], c.Index(bp + ".max", i),
                            "expected max >= min (" + std::to_string((*lo)[i]) + "), got " +
                                std::to_string((*hi)[i]));
                  o.ivr.box(i, 0) = (*lo)[i];
                  o.ivr.box(i, 1) = (*hi)[i];
                }
              } else if (lo && hi) {
                c.Error(bx["max"], bp + ".max", "expected as many values as min");
              }
            }
          }
          if (const YAML::Node cf = iv["configurations"]) {
            const std::string cp = ip + ".configurations";
            if (!cf.IsSequence() || cf.size() == 0) {
              c.Error(cf, cp, "expected a non-empty list of configurations (lists of rad)");
            } else {
              std::vector<std::vector<double>> qs;
              for (size_t j = 0; j < cf.size(); ++j) {
                if (auto v = c.Numbers(cf[j], c.Index(cp, j), "a joint value in rad")) {
                  joint_list(cf[j], c.Index(cp, j), v->size());
                  if (!qs.empty() && v->size() != qs.front().size()) continue;  // named above
                  qs.push_back(*v);
                }
              }
              if (qs.size() == cf.size()) {
                o.ivr.reference.resize(static_cast<Eigen::Index>(qs.front().size()),
                                       static_cast<Eigen::Index>(qs.size()));
                for (size_t j = 0; j < qs.size(); ++j)
                  o.ivr.reference.col(j) =
                      Eigen::Map<const Eigen::VectorXd>(qs[j].data(), qs[j].size());
              }
            }
          }
        }
      }
      if (const YAML::Node be = st["beta"]) {
        const std::string bp = sp + ".beta";
        if (c.CheckMap(be, bp, {"delta", "a", "b", "r", "scale"})) {
          if (be["delta"]) {
            if (auto v = c.Number(be["delta"], bp + ".delta", "a probability in (0, 1)",
                                  [](double x) { return x > 0 && x < 1; }))
              o.beta.delta = *v;
          }
          if (be["a"]) {
            if (auto v = c.Number(be["a"], bp + ".a", "a positive constant", kPositive))
              o.beta.a = *v;
          }
          if (be["b"]) {
            if (auto v = c.Number(be["b"], bp + ".b", "a positive constant", kPositive))
              o.beta.b = *v;
          }
          if (be["r"]) {
            if (auto v =
                    c.Number(be["r"], bp + ".r",
                             "a non-negative domain side in rad (0: from the pool)", kNonNegative))
              o.beta.r = *v;
          }
          if (be["scale"]) {
            if (auto v =
                    c.Number(be["scale"], bp + ".scale", "a non-negative factor", kNonNegative))
              o.beta.scale = *v;
          }
        }
      }
    }
  }

  // ---- test set
  if (const YAML::Node ts = root["test_set"]) {
    const std::string tp = "test_set";
    if (c.CheckMap(ts, tp, {"size", "seed", "line"})) {
      if (ts["size"]) {
        if (auto v = c.Integer(ts["size"], tp + ".size", "a non-negative number of poses", 0,
                               kMaxTestSize))
          s.test_set.random_size = static_cast<int>(*v);
      }
      if (ts["seed"]) {
        if (auto v = c.Integer(ts["seed"], tp + ".seed", "a positive integer (0: derived)", 0))
          s.test_set.seed = *v;
      }
      if (const YAML::Node ln = ts["line"]) {
        const std::string lp = tp + ".line";
        if (ln.IsScalar()) {
          if (auto v = c.Bool(ln, lp)) s.test_set.line.enabled = *v;
        } else if (c.CheckMap(ln, lp, {"points", "length", "direction", "center_q"})) {
          auto& l = s.test_set.line;
          if (ln["points"]) {
            if (auto v =
                    c.Integer(ln["points"], lp + ".points", "at least 2 points", 2, kMaxLinePoints))
              l.points = static_cast<int>(*v);
          }
          if (ln["length"]) {
            if (auto v =
                    c.Number(ln["length"], lp + ".length", "a positive length in m", kPositive))
              l.length = *v;
          }
          if (ln["direction"]) {
            if (auto v = c.Vector3(ln["direction"], lp + ".direction", "a direction component")) {
              if (v->norm() == 0)
                c.Error(ln["direction"], lp + ".direction", "expected a non-zero vector");
              else
                l.direction = v->normalized();
            }
          }
          if (ln["center_q"]) {
            if (auto v = c.Numbers(ln["center_q"], lp + ".center_q", "a joint value in rad")) {
              l.center_q = *v;
              joint_list(ln["center_q"], lp + ".center_q", v->size());
            }
          }
        }
      }
    }
  }
  if (s.external) {
    // Measurements come from a real arm (twincal ask/tell): nothing to distort, no truth.
    if (root["distortions"])
      c.Error(root["distortions"], "distortions",
              "source: external takes its measurements from outside (twincal tell); remove the "
              "distortions");
    if (root["test_set"])
      c.Error(root["test_set"], "test_set",
              "source: external has no truth to score a test set against; give measured check "
              "poses with `twincal session start --check FILE` instead");
  } else if (s.test_set.random_size == 0 && !s.test_set.line.enabled)
    c.Error(root["test_set"] ? c.Line(root["test_set"]) : 1, "test_set",
            "expected at least one test pose (size > 0 or a line)");

  // ---- cross-field checks
  if (s.simulator == "kinematic" && s.distortions.NeedsDynamics())
    c.Error(root["simulator"], "simulator",
            "bending, backlash and payload need simulator: bullet (the kinematic simulator "
            "applies geometric errors and encoder offsets only)");
  if (s.sensor.position_only && s.calibrator.residual.outputs != calib::ResidualOutputs::kPosition)
    c.Error(root["calibrator"].IsMap() && root["calibrator"]["outputs"]
                ? root["calibrator"]["outputs"]
                : root["sensor"],
            "calibrator.outputs", "a position-only sensor needs outputs: position");
  if (s.calibrator.batch_size > 1 && s.strategy.name != "batch-ucb" &&
      s.strategy.name != "random" && s.strategy.name != "ivr")
    c.Error(root["strategy"]["batch_size"], "strategy.batch_size",
            "batch_size > 1 needs strategy batch-ucb, ivr or random, got " + s.strategy.name);

  if (s.calibrator.pool.refine.enabled && !calib::StrategyHasAcquisition(s.strategy.name))
    c.Error(root["calibrator"]["pool"]["refine"], "calibrator.pool.refine",
            "refining the pool around the best candidates needs a strategy with an acquisition "
            "(gp-ucb, ei, batch-ucb or ivr), got " +
                s.strategy.name + " (remove the refine block or set it to false)");

  // ---- per-joint checks against the robot
  if (check_robot && !s.robot_file.empty() && Exists(s.robot_file)) {
    try {
      const kinematics::RobotModel model = kinematics::LoadRobot(s.robot_file, s.load);
      const size_t n = static_cast<size_t>(model.num_joints());
      for (const auto& jl : joint_lists) {
        if (jl.size != n)
          c.Error(jl.line, jl.path,
                  "expected " + std::to_string(n) + " values (one per joint of " + model.name() +
                      "), got " + std::to_string(jl.size));
      }
      if (s.distortions.geometric.mode == GeometricDistortion::Mode::kRandom &&
          Exists(s.distortions.geometric.bounds_file)) {
        if (!model.dh()) {
          c.Error(root["distortions"]["geometric"]["bounds"], "distortions.geometric.bounds",
                  "DH bounds need a robot with a DH table (a .dh.yaml robot file)");
        } else {
          try {
            calib::LoadDhBounds(s.distortions.geometric.bounds_file, model);
          } catch (const std::exception& e) {
            c.Error(root["distortions"]["geometric"]["bounds"], "distortions.geometric.bounds",
                    e.what());
          }
        }
      }
      if (s.test_set.line.center_q.size() == n) {
        const Eigen::VectorXd q =
            Eigen::Map<const Eigen::VectorXd>(s.test_set.line.center_q.data(), n);
        const std::string why = model.CheckLimits(q);
        if (!why.empty())
          c.Error(root["test_set"]["line"]["center_q"], "test_set.line.center_q", why);
      }
    } catch (const kinematics::ModelError& e) {
      c.Error(robot["file"], "robot.file", std::string("cannot load the robot: ") + e.what());
    }
  }

  if (!c.empty()) throw ScenarioError(c.Sorted());
  s.calibrator.parametric.gravity_base = s.environment.gravity;
  s.ApplySeeds();
  return s;
}

}  // namespace twincal::app
