// SPDX-License-Identifier: MIT
#include "report_html.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "journal.h"
#include "json_error.h"
#include "results.h"
#include "scenario.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReadFile(const fs::path& p, bool binary = false) {
  std::ifstream in(p, binary ? std::ios::binary : std::ios::in);
  if (!in) throw std::invalid_argument(p.string() + ": cannot read");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

json ReadJson(const fs::path& p) {
  try {
    return json::parse(ReadFile(p));
  } catch (const json::exception& e) {
    throw std::invalid_argument(p.string() + ": not valid JSON: " + JsonErrorText(e));
  }
}

// Field `key` of object j (read from `file`), or an error naming both.
const json& Field(const json& j, const std::string& key, const fs::path& file) {
  if (!j.is_object() || !j.contains(key))
    throw std::invalid_argument(file.string() + ": missing field '" + key + "'");
  return j.at(key);
}

std::string Base64(const std::string& bytes) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kTable[(v >> s) & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kTable[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A CSV file with a header row: columns by name, rows of doubles (non-numeric cells of the
// columns asked for are errors naming file:line and column).
struct Csv {
  fs::path file;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  static Csv Read(const fs::path& file) {
    Csv c{file, {}, {}};
    std::istringstream in(ReadFile(file));
    std::string line;
    auto split = [](const std::string& s) {
      std::vector<std::string> cells;
      std::stringstream ss(s);
      std::string cell;
      while (std::getline(ss, cell, ',')) cells.push_back(cell);
      return cells;
    };
    if (!std::getline(in, line)) throw std::invalid_argument(file.string() + ": empty");
    c.header = split(line);
    int n = 1;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty()) continue;
      auto cells = split(line);
      if (cells.size() != c.header.size())
        throw std::invalid_argument(file.string() + ":" + std::to_string(n) + ": expected " +
                                    std::to_string(c.header.size()) + " fields, got " +
                                    std::to_string(cells.size()));
      c.rows.push_back(std::move(cells));
    }
    return c;
  }
  int Column(const std::string& name) const {
    auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end())
      throw std::invalid_argument(file.string() + ":1: missing column '" + name + "'");
    return static_cast<int>(it - header.begin());
  }
  double Number(size_t row, int col) const {
    const std::string& s = rows[row][col];
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0')
      throw std::invalid_argument(file.string() + ":" + std::to_string(row + 2) + ": column '" +
                                  header[col] + "': expected a number, got \"" + s + "\"");
    return v;
  }
};

json Vec3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// The robot as the page draws it: the exported URDF with its mesh files embedded.
json RobotJson(const kinematics::RobotModel& model) {
  std::string urdf = kinematics::ExportUrdf(model);
  json meshes = json::object();
  std::map<std::string, std::string> key_of_path;
  for (const auto& body : model.bodies()) {
    for (const auto& g : body.visuals) {
      if (g.type != kinematics::GeometryType::kMesh || g.mesh_path.empty()) continue;
      if (key_of_path.count(g.mesh_path)) continue;
      std::string ext = fs::path(g.mesh_path).extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      const std::string key = "mesh" + std::to_string(key_of_path.size()) + ext;
      key_of_path[g.mesh_path] = key;
      meshes[key] = {{"format", ext.empty() ? "" : ext.substr(1)},
                     {"source", g.mesh_uri},
                     {"base64", Base64(ReadFile(g.mesh_path, /*binary=*/true))}};
    }
  }
  // ExportUrdf writes a resolved mesh as filename="file://PATH".
  for (const auto& [path, key] : key_of_path) {
    const std::string from = "filename=\"file://" + path + "\"";
    const std::string to = "filename=\"" + key + "\"";
    for (size_t at = urdf.find(from); at != std::string::npos; at = urdf.find(from, at))
      urdf.replace(at, from.size(), to), at += to.size();
  }
  json joints = json::array();
  for (const auto& j : model.joints()) joints.push_back(j.name);
  return {{"name", model.name()},
          {"urdf", urdf},
          {"joints", joints},
          {"links", RobotLinkNames(model)},
          {"meshes", meshes}};
}

// Everything the page needs about one run directory.
json RunJson(const fs::path& dir, const std::string& label) {
  const fs::path results_file = dir / "results.json";
  json results = ReadJson(results_file);
  const json& sj = Field(results, "scenario", results_file);
  const std::string text = Field(sj, "text", results_file).get<std::string>();
  const fs::path scenario_file = Field(sj, "file", results_file).get<std::string>();
  // The scenario as the run read it: its relative paths resolve against its folder.
  const Scenario s =
      LoadScenarioString(text, scenario_file.string(), scenario_file.parent_path().string(),
                         /*check_robot=*/false);
  const kinematics::RobotModel model = kinematics::LoadRobot(s.robot_file, s.load);
  results["scenario"].erase("text");

  json run;
  run["label"] = label;
  run["results"] = results;
  run["robot"] = RobotJson(model);

  const JournalContents journal = Journal::Inspect((dir / Journal::kFileName).string());
  const Eigen::Isometry3d X_base_meas = s.twin.sensor.X_meas_base.inverse();
  json q = json::array(), p = json::array();
  for (const auto& m : journal.measurements) {
    q.push_back(std::vector<double>(m.q.data(), m.q.data() + m.q.size()));
    p.push_back(Vec3(X_base_meas * m.X_meas_tool.translation()));
  }
  run["measurements"] = {{"q", q}, {"p_base", p}};

  const Csv errors = Csv::Read(dir / "errors.csv");
  const int n = model.num_joints();
  const int c_err = errors.Column("position_error_m");
  std::vector<int> c_q;
  for (int k = 1; k <= n; ++k) c_q.push_back(errors.Column("q" + std::to_string(k)));
  json tp = json::array(), te = json::array();
  for (size_t r = 0; r < errors.rows.size(); ++r) {
    Eigen::VectorXd qi(n);
    for (int k = 0; k < n; ++k) qi[k] = errors.Number(r, c_q[k]);
    tp.push_back(Vec3(model.ToolPose(qi).translation()));
    te.push_back(errors.Number(r, c_err));
  }
  run["test"] = {{"p_base", tp}, {"position_error", te}};

  json ls = json::array(), le = json::array();
  if (fs::exists(dir / "line.csv")) {
    const Csv line = Csv::Read(dir / "line.csv");
    const int c_s = line.Column("s_m"), c_e = line.Column("position_error_m");
    for (size_t r = 0; r < line.rows.size(); ++r) {
      ls.push_back(line.Number(r, c_s));
      le.push_back(line.Number(r, c_e));
    }
  }
  run["line"] = {{"s", ls}, {"position_error", le}};

  json boxes = json::array();
  // A scenario's boxes are axis-aligned (environment.keep_out: {min, max}).
  const twin::EnvironmentOptions& env = s.twin.environment;
  for (const twin::KeepOutBox& b : env.keep_out) {
    const Eigen::Vector3d c = b.X_base_box.translation();
    boxes.push_back({{"min", Vec3(c - 0.5 * b.size)}, {"max", Vec3(c + 0.5 * b.size)}});
  }
  run["environment"] = {{"ground_height", env.ground ? json(env.ground_height) : json(nullptr)},
                        {"keep_out", boxes}};
  return run;
}

json SweepJson(const fs::path& dir, fs::path* shown_run, std::string* label) {
  const fs::path file = dir / "sweep.json";
  const json sweep = ReadJson(file);
  json out;
  out["seeds"] = Field(sweep, "seeds", file).size();
  out["strategies"] = json::array();
  for (const auto& [name, st] : Field(sweep, "strategies", file).items()) {
    out["strategies"].push_back({{"name", name},
                                 {"runs_ok", st.value("runs_ok", 0)},
                                 {"mean", st.value("final_position_rms_mean", 0.0)},
                                 {"median", st.value("final_position_rms_median", 0.0)}});
    if (!shown_run->empty()) continue;
    for (const auto& r : st.value("runs", json::array())) {
      if (r.value("exit_code", 1) != 0) continue;
      // A run's folder is DIR/STRATEGY/seed-N (sweep.json's "dir" may be relative to
      // where the sweep was started).
      const fs::path run_dir = dir / name / ("seed-" + std::to_string(r.value("seed", 0)));
      if (!fs::exists(run_dir / "results.json")) continue;
      *shown_run = run_dir;
      *label = name + ", seed " + std::to_string(r.value("seed", 0));
      break;
    }
  }
  if (shown_run->empty())
    throw std::invalid_argument(file.string() + ": no successful run with a results.json");
  const Csv curve = Csv::Read(dir / "sweep_curve.csv");
  const int c_st = curve.Column("strategy"), c_seed = curve.Column("seed"),
            c_n = curve.Column("num_measurements"), c_rms = curve.Column("position_rms_m");
  out["curve"] = json::array();
  for (size_t r = 0; r < curve.rows.size(); ++r) {
    out["curve"].push_back({{"strategy", curve.rows[r][c_st]},
                            {"seed", curve.Number(r, c_seed)},
                            {"n", curve.Number(r, c_n)},
                            {"position_rms", curve.Number(r, c_rms)}});
  }
  out["scenario"] = sweep.value("scenario", "");
  return out;
}

}  // namespace

std::string ReportTemplatePath() {
  if (const char* env = std::getenv("TWINCAL_REPORT_TEMPLATE")) return env;
#ifdef TWINCAL_REPORT_TEMPLATE_BUILT
  if (fs::exists(TWINCAL_REPORT_TEMPLATE_BUILT)) return TWINCAL_REPORT_TEMPLATE_BUILT;
#endif
  return "";
}

std::string WriteHtmlReport(const std::string& dir_name) {
  const fs::path dir(dir_name);
  const std::string tpl_path = ReportTemplatePath();
  if (tpl_path.empty() || !fs::exists(tpl_path))
    throw std::runtime_error(
        "the HTML report template is missing (" +
        (tpl_path.empty() ? std::string("not built") : tpl_path) +
        "): run scripts/setup.sh (npm ci in web/), then re-run cmake and build, or set "
        "TWINCAL_REPORT_TEMPLATE");
  json data;
  if (fs::exists(dir / "sweep.json")) {
    fs::path shown;
    std::string label;
    data["sweep"] = SweepJson(dir, &shown, &label);
    data["run"] = RunJson(shown, label);
    data["title"] = "sweep of " + data["sweep"]["scenario"].get<std::string>();
  } else {
    if (!fs::exists(dir / "results.json"))
      throw std::invalid_argument(dir_name + ": no results.json or sweep.json here");
    data["sweep"] = nullptr;
    data["run"] = RunJson(dir, "this run");
    const json& sc = data["run"]["results"]["scenario"];
    data["title"] =
        sc.value("name", "?") + " — " + sc.value("strategy", "?") + ", " + sc.value("model", "?");
  }
  // "</" inside the JSON would close the script element: escape the slash (valid JSON).
  std::string payload = data.dump();
  for (size_t at = payload.find("</"); at != std::string::npos; at = payload.find("</", at + 3))
    payload.replace(at, 2, "<\\/");
  std::string page = ReadFile(tpl_path);
  const std::string marker = "<!--TWINCAL_DATA-->";
  const size_t at = page.find(marker);
  if (at == std::string::npos)
    throw std::runtime_error(tpl_path + ": not a report template (no " + marker + ")");
  page.replace(at, marker.size(),
               "<script type=\"application/json\" id=\"twincal-data\">" + payload + "</script>");
  const fs::path out = dir / "report.html";
  std::ofstream f(out, std::ios::binary);
  if (!(f << page)) throw std::runtime_error(out.string() + ": cannot write");
  return out.string();
}

bool TryWriteHtmlReport(const std::string& dir, std::string* message) {
  try {
    *message = WriteHtmlReport(dir);
    return true;
  } catch (const std::exception& e) {
    *message = e.what();
    return false;
  }
}

}  // namespace twincal::app
