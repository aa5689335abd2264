// SPDX-License-Identifier: MIT
#include "results.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "twincal/calib/corrected_model.h"
#include "twincal/calib/parametric_calibration.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/kinematics/atomic_file.h"
#include "twincal/kinematics/robot_io.h"
#include "version.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json MetricsJson(const calib::Metrics& m) {
  return {{"num_measurements", m.num_measurements},
          {"position_rms", m.position_rms},
          {"position_median", m.position_median},
          {"position_max", m.position_max},
          {"rotation_rms", m.rotation_rms},
          {"rotation_median", m.rotation_median},
          {"rotation_max", m.rotation_max},
          {"paper_norm", m.paper_norm},
          {"seconds", m.seconds}};
}

// A file built in memory and written atomically by Commit (kinematics/atomic_file.h).
class OutFile : public std::ostringstream {
 public:
  explicit OutFile(fs::path path) : path_(std::move(path)) { precision(17); }
  void Commit() { kinematics::WriteFileAtomically(path_.string(), str()); }

 private:
  fs::path path_;
};

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

json ParametricStepsJson(const calib::RunResult::ParametricSteps& steps) {
  return {{"run", steps.run},
          {"skipped", steps.skipped},
          {"failed", steps.failed},
          {"last_failure", steps.last_failure}};
}

json ParametricJson(const calib::ParametricEstimate& e) {
  json terms = json::array();
  const int P = static_cast<int>(e.parameters.size());
  for (int i = P; i < static_cast<int>(e.all_names.size()); ++i) {
    if (i >= e.stddev.size() || !(e.stddev[i] > 0)) continue;  // not estimated
    terms.push_back(
        {{"name", e.all_names[i]}, {"value", e.all_values[i]}, {"stddev", e.stddev[i]}});
  }
  double geometry_max_stddev = 0;
  for (int i = 0; i < P && i < e.stddev.size(); ++i)
    geometry_max_stddev = std::max(geometry_max_stddev, e.stddev[i]);
  return {{"termination", calib::ToString(e.summary.termination_type)},
          {"message", e.summary.message},
          {"estimated", e.summary.num_estimated},
          {"fit_rms_position_m", e.summary.rms_position},
          {"geometry_max_stddev", geometry_max_stddev},
          {"terms", terms}};
}

std::vector<std::string> RobotLinkNames(const kinematics::RobotModel& model) {
  std::vector<std::string> names;
  for (const auto& b : model.bodies()) names.push_back(b.name);
  if (model.tool_link() != model.bodies().back().name) names.push_back(model.tool_link());
  return names;
}

namespace {

// results.json's content (docs/scenarios.md describes the fields).
json ResultsJson(const RunRecord& r) {
  const Scenario& s = *r.scenario;
  const calib::RunResult& res = *r.result;
  json j;
  j["twincal_version"] = kTwincalVersion;
  j["scenario"] = {{"name", s.name},
                   {"file", s.path},
                   {"text", s.text},
                   {"hash", HashHex(s.text)},
                   {"simulator", s.simulator},
                   {"robot", s.robot_file},
                   {"model", calib::ToString(s.calibrator.model)},
                   {"outputs", calib::ToString(s.calibrator.residual.outputs)},
                   {"strategy", s.strategy.name},
                   {"budget", s.calibrator.budget},
                   {"batch_size", s.calibrator.batch_size}};
  j["seeds"] = {{"seed", s.seed},
                {"distortions", s.DistortionSeed()},
                {"pool", s.PoolSeed()},
                {"test_set", s.TestSetSeed()},
                {"strategy", s.StrategySeed()},
                {"hyperparameters", s.HyperparameterSeed()}};
  if (r.nominal) {
    json joints = json::array();
    for (const auto& jt : r.nominal->joints()) joints.push_back(jt.name);
    j["robot"] = {
        {"name", r.nominal->name()}, {"links", RobotLinkNames(*r.nominal)}, {"joints", joints}};
  }
  j["source"] = r.source_description;
  j["journal"] = {{"identity", r.journal_hash}, {"replayed", r.replayed}};
  j["test_set"] = {{"size", r.holdout->set.q.size()},
                   {"random", r.holdout->line_begin},
                   {"line_points", r.holdout->line_count},
                   {"line_points_unsafe", r.holdout->line_skipped_unsafe},
                   {"truth_failed", r.holdout->truth_failed},
                   {"truth_last_failure", r.holdout->truth_last_failure}};
  const calib::PoolRefinementOptions& refine = s.calibrator.pool.refine;
  j["pool"] = {{"size", res.pool_size},
               {"rejected_unsafe", res.pool_rejected_unsafe},
               {"storage", s.calibrator.pool_storage == calib::PoolStorage::kFloat32 ? "float32"
                                                                                      : "float64"},
               {"posterior_bytes", res.pool_posterior_bytes},
               {"refine",
                {{"enabled", refine.enabled},
                 {"centers", refine.centers},
                 {"per_center", refine.per_center},
                 {"radius", refine.radius},
                 {"drawn", res.refined_drawn},
                 {"added", res.refined_added},
                 {"rejected_out_of_limits", res.refined_rejected_out_of_limits},
                 {"rejected_unsafe", res.refined_rejected_unsafe},
                 {"selected", res.refined_selected}}}};
  j["commanded"] = {{"out_of_limits", res.commanded_out_of_limits},
                    {"unsafe", res.commanded_unsafe}};
  j["initial"] = MetricsJson(res.initial);
  json curve = json::array();
  for (const auto& m : res.curve) curve.push_back(MetricsJson(m));
  j["curve"] = curve;
  j["final"] = res.curve.empty() ? MetricsJson(res.initial) : MetricsJson(res.curve.back());
  if (r.calibrator && s.calibrator.model != calib::ModelKind::kNonparametric) {
    j["parametric"] = ParametricJson(r.calibrator->estimate());
  }
  j["parametric_steps"] = ParametricStepsJson(res.parametric_steps);
  j["failed_poses"] = {{"failed", res.failed_poses.failed},
                       {"last_failure", res.failed_poses.last_failure}};
  j["stop_reason"] = res.stop_reason;
  j["measurements"] = res.measurements.size();
  const auto& ph = res.phase_seconds;
  j["timings"] = {{"setup_seconds", r.setup_seconds},
                  {"run_seconds", r.run_seconds},
                  {"total_seconds", r.total_seconds},
                  {"phases",
                   {{"select_seconds", ph.select},
                    {"parametric_seconds", ph.parametric},
                    {"refit_seconds", ph.refit},
                    {"pool_update_seconds", ph.pool_update},
                    {"score_seconds", ph.score}}},
                  {"refits", {{"run", res.refits_run}, {"skipped", res.refits_skipped}}}};
  return j;
}

// One row per point of the learning curve (the initial metrics first).
void WriteCurveCsv(const fs::path& dir, const calib::RunResult& res) {
  OutFile f(dir / "curve.csv");
  f << "num_measurements,position_rms_m,position_median_m,position_max_m,rotation_rms_rad,"
       "rotation_median_rad,rotation_max_rad,paper_norm,seconds\n";
  auto row = [&](const calib::Metrics& m) {
    f << m.num_measurements << ',' << m.position_rms << ',' << m.position_median << ','
      << m.position_max << ',' << m.rotation_rms << ',' << m.rotation_median << ','
      << m.rotation_max << ',' << m.paper_norm << ',' << m.seconds << '\n';
  };
  row(res.initial);
  for (const auto& m : res.curve) row(m);
  f.Commit();
}

// One row per hold-out configuration: its final error and q.
void WriteErrorsCsv(const fs::path& dir, const RunRecord& r) {
  const auto& fe = r.result->final_errors;
  OutFile f(dir / "errors.csv");
  f << "index,kind,ex_m,ey_m,ez_m,position_error_m,rotation_error_rad";
  const int n = r.holdout->set.q.empty() ? 0 : static_cast<int>(r.holdout->set.q[0].size());
  for (int k = 0; k < n; ++k) f << ",q" << (k + 1);
  f << '\n';
  for (size_t i = 0; i < fe.position_error.size(); ++i) {
    const auto& e = fe.position_error[i];
    const bool line = static_cast<int>(i) >= r.holdout->line_begin;
    f << i << ',' << (line ? "line" : "random") << ',' << e.x() << ',' << e.y() << ',' << e.z()
      << ',' << e.norm() << ',' << (i < fe.rotation_error.size() ? fe.rotation_error[i] : 0.0);
    for (int k = 0; k < n; ++k) f << ',' << r.holdout->set.q[i][k];
    f << '\n';
  }
  f.Commit();
}

// The straight-line test: one row per (safe) line point.
void WriteLineCsv(const fs::path& dir, const RunRecord& r) {
  const auto& fe = r.result->final_errors;
  OutFile f(dir / "line.csv");
  f << "s_m,target_x_m,target_y_m,target_z_m,position_error_m,rotation_error_rad\n";
  for (int k = 0; k < r.holdout->line_count; ++k) {
    const size_t i = r.holdout->line_begin + k;
    if (i >= fe.position_error.size()) break;
    const auto& t = r.holdout->line_target[k];
    f << r.holdout->line_s[k] << ',' << t.x() << ',' << t.y() << ',' << t.z() << ','
      << fe.position_error[i].norm() << ','
      << (i < fe.rotation_error.size() ? fe.rotation_error[i] : 0.0) << '\n';
  }
  f.Commit();
}

}  // namespace

void WriteResults(const std::string& dir_name, const RunRecord& r) {
  const fs::path dir(dir_name);
  const Scenario& s = *r.scenario;
  {
    OutFile f(dir / "results.json");
    f << ResultsJson(r).dump(2) << "\n";
    f.Commit();
  }
  WriteCurveCsv(dir, *r.result);
  WriteErrorsCsv(dir, r);
  if (r.holdout->line_count > 0) WriteLineCsv(dir, r);
  if (r.calibrator) calib::SaveCorrectedModel(*r.calibrator, (dir / "model.yaml").string());
  if (s.calibrator.model != calib::ModelKind::kNonparametric && r.calibrator) {
    OutFile f(dir / "corrected.urdf");
    f << calib::ExportCalibratedUrdf(r.calibrator->parametric(),
                                     calib::UncarriedTerms(r.calibrator->estimate()));
    f.Commit();
  }
}

std::string PlotScriptPath() {
  if (const char* env = std::getenv("TWINCAL_PLOT_SCRIPT")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
#ifdef TWINCAL_SOURCE_DIR
  candidates.push_back(fs::path(TWINCAL_SOURCE_DIR) / "scripts/plot_results.py");
#endif
  if (!ec) {
    candidates.push_back(exe.parent_path() / "../../scripts/plot_results.py");
    candidates.push_back(exe.parent_path() / "../share/twincal/plot_results.py");
  }
  for (const auto& c : candidates)
    if (fs::exists(c)) return fs::weakly_canonical(c).string();
  return "";
}

bool DrawPlots(const std::string& dir, std::string* message) {
  const std::string script = PlotScriptPath();
  if (script.empty()) {
    if (message) *message = "scripts/plot_results.py not found: no plots";
    return false;
  }
  // The first interpreter that has matplotlib: $TWINCAL_PYTHON, python3 on the PATH (may be
  // a virtualenv or pyenv without it), then Debian's /usr/bin/python3 (python3-matplotlib).
  std::vector<std::string> interpreters;
  if (const char* env = std::getenv("TWINCAL_PYTHON")) interpreters.push_back(env);
  interpreters.push_back("python3");
  interpreters.push_back("/usr/bin/python3");
  std::string python;
  for (const auto& py : interpreters) {
    if (std::system((ShellQuote(py) + " -c 'import matplotlib' >/dev/null 2>&1").c_str()) == 0) {
      python = py;
      break;
    }
  }
  if (python.empty()) {
    if (message) *message = "python3 with matplotlib not available: no plots";
    return false;
  }
  const std::string cmd =
      ShellQuote(python) + " " + ShellQuote(script) + " " + ShellQuote(dir) + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  if (p) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
  }
  const int rc = p ? pclose(p) : -1;
  if (message) *message = out;
  return rc == 0;
}

}  // namespace twincal::app
