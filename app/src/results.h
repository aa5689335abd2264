// SPDX-License-Identifier: MIT
// What a run leaves in its directory: results.json, curve.csv (hold-out error against the
// number of measurements), line.csv (error along the test line), errors.csv (per test
// point), the corrected URDF when the model has a parametric part, and PNG plots.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenario.h"
#include "test_set.h"
#include "twincal/calib/calibrator.h"

namespace twincal::app {

struct RunRecord {
  const Scenario* scenario = nullptr;
  const HoldOutSet* holdout = nullptr;
  const calib::RunResult* result = nullptr;
  const calib::Calibrator* calibrator = nullptr;
  const kinematics::RobotModel* nominal = nullptr;  ///< for results.json "robot"
  std::string source_description;
  std::string journal_hash;  ///< identity key of the journal
  int replayed = 0;          ///< measurements taken from the journal (resumed run)
  double setup_seconds = 0, run_seconds = 0, total_seconds = 0;
};

/// The URDF link names of the model as kinematics::ExportUrdf writes them: the bodies, then
/// the tool link when it is not the last body.
std::vector<std::string> RobotLinkNames(const kinematics::RobotModel& model);

/// Writes the result files into dir (which exists). Throws std::runtime_error on I/O errors.
void WriteResults(const std::string& dir, const RunRecord& record);

/// The parametric estimate's outcome and its non-geometric terms (physical terms, measurement
/// frame, marker) with their posterior standard deviations, as in results.json "parametric".
nlohmann::json ParametricJson(const calib::ParametricEstimate& estimate);
/// An outcome count in results.json's vocabulary: {run, skipped, failed, last_failure}.
nlohmann::json ParametricStepsJson(const calib::RunResult::ParametricSteps& steps);

/// The plotting script (scripts/plot_results.py), or "" when it cannot be found.
std::string PlotScriptPath();
/// Runs the plotting script on a run or sweep directory. Returns false (and *message) when
/// python3, matplotlib or the script is missing or it fails.
bool DrawPlots(const std::string& dir, std::string* message);

}  // namespace twincal::app
