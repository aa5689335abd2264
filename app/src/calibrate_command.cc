// SPDX-License-Identifier: MIT
// twincal calibrate: offline calibration of a robot from a recorded measurement CSV.
// twincal predict: the corrected pose of a saved model at given joint values.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "q_parse.h"
#include "results.h"
#include "robot_args.h"
#include "run_memory.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/corrected_model.h"
#include "twincal/calib/measurement_csv.h"
#include "twincal/calib/parametric_calibration.h"
#include "twincal/kinematics/atomic_file.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

// RMS over the measurements of the position (m) and rotation (rad) fit residuals, from one
// batched mean-only prediction at every measured configuration.
std::pair<double, double> FitRms(const calib::Calibrator& c,
                                 const std::vector<calib::Measurement>& ms) {
  Eigen::MatrixXd Q(c.nominal().num_joints(), static_cast<Eigen::Index>(ms.size()));
  for (size_t i = 0; i < ms.size(); ++i) Q.col(static_cast<Eigen::Index>(i)) = ms[i].q;
  const std::vector<calib::CorrectedPose> predicted =
      c.PredictMany(Q, calib::PredictWhat::kMeanOnly);
  double sp = 0, sr = 0;
  int nr = 0;
  for (size_t i = 0; i < ms.size(); ++i) {
    const kinematics::Vector6d e =
        kinematics::PoseError(ms[i].X_meas_tool, predicted[i].X_meas_tool);
    sp += e.head<3>().squaredNorm();
    if (!ms[i].position_only) {
      sr += e.tail<3>().squaredNorm();
      ++nr;
    }
  }
  return {std::sqrt(sp / std::max<size_t>(ms.size(), 1)), nr ? std::sqrt(sr / nr) : 0.0};
}

struct CalibrateArgs {
  RobotArgs robot;
  std::string data, model = "hybrid", out = "calibration", outputs;
  std::vector<std::string> physics;
  int max_gp_rows = calib::kDefaultMaxGpRows;
  std::string gp = "exact", inducing_selection = "strided";
  calib::ResidualModelOptions residual;  // inducing_points and fit_max_rows from the flags
  bool inducing_points_given = false, inducing_selection_given = false;
};

// The log fits an offline calibration of `robot` and --out can be a folder; else prints
// why and returns false (bad input).
bool CheckLog(const CalibrateArgs& opt, const kinematics::RobotModel& robot,
              const std::vector<calib::Measurement>& measurements) {
  if (measurements.empty()) {
    std::cerr << "twincal: error: " << opt.data << ": no measurement rows\n";
    return false;
  }
  // The model file keeps every row (corrected_model.h); the GP's own cap is max_gp_rows.
  if (measurements.size() > calib::kMaxModelMeasurements) {
    std::cerr << "twincal: error: " << opt.data << ": " << measurements.size()
              << " measurement rows, more than the " << calib::kMaxModelMeasurements
              << " a model file holds; calibrate from a subset\n";
    return false;
  }
  std::error_code out_ec;
  if (fs::exists(opt.out, out_ec) && !fs::is_directory(opt.out, out_ec)) {
    std::cerr << "twincal: error: --out: " << opt.out << " exists and is not a directory\n";
    return false;
  }
  for (size_t i = 0; i < measurements.size(); ++i) {
    if (const std::string e = robot.CheckLimits(measurements[i].q); !e.empty()) {
      std::cerr << "twincal: error: " << opt.data << ": row " << i + 1 << ": " << e << "\n";
      return false;
    }
  }
  return true;
}

// Memory of the offline GP (doubles x 8; run_memory.h): none for the parametric model; the
// exact GP's factor and fit matrices, 3 G N^2; the inducing GP's 3 G m^2 + G m 2048 (inducing.h)
// plus its exact hyperparameter fit on F = min(N, fit_max_rows) rows, 3 G F^2, plus with
// pivoted-Cholesky selection the partial factor, G N m (pivoted_cholesky.h).
double OfflineGpBytes(const calib::CalibratorOptions& co, std::size_t rows) {
  if (co.model == calib::ModelKind::kParametric) return 0.0;
  const double g = co.residual.gp.shared_kernel ? 1.0 : calib::NumOutputs(co.residual.outputs);
  const double n = static_cast<double>(rows);
  if (co.residual.approximation == calib::GpApproximation::kExact) return 3.0 * g * n * n * 8.0;
  const double m = std::min<double>(n, co.residual.inducing_points);
  const double f = std::min<double>(n, co.residual.fit_max_rows);
  const double pivot =
      co.residual.inducing_selection == calib::InducingSelection::kPivotedCholesky ? n * m : 0.0;
  return g * (3.0 * m * m + 2048.0 * m + 3.0 * f * f + pivot) * 8.0;
}

// The calibrator's options from the flags and the log, or nullopt after printing why (the
// exact-GP cap, outputs a position-only log cannot have, not enough memory).
std::optional<calib::CalibratorOptions> CalibratorOptionsFor(
    const CalibrateArgs& opt, const std::vector<calib::Measurement>& measurements) {
  calib::CalibratorOptions co;
  co.model = opt.model == "parametric"      ? calib::ModelKind::kParametric
             : opt.model == "nonparametric" ? calib::ModelKind::kNonparametric
                                            : calib::ModelKind::kHybrid;
  co.max_gp_rows = opt.max_gp_rows;
  co.residual = opt.residual;
  calib::ParseGpApproximation(opt.gp, &co.residual.approximation);
  const bool exact = co.residual.approximation == calib::GpApproximation::kExact;
  calib::ParseInducingSelection(opt.inducing_selection, &co.residual.inducing_selection);
  if (exact && (opt.inducing_points_given || opt.inducing_selection_given)) {
    std::cerr << "twincal: error: "
              << (opt.inducing_points_given ? "--inducing-points" : "--inducing-selection")
              << ": only with --gp inducing\n";
    return std::nullopt;
  }
  if (co.model != calib::ModelKind::kParametric && exact && co.max_gp_rows > 0 &&
      measurements.size() > static_cast<size_t>(co.max_gp_rows)) {
    std::cerr << "twincal: error: " << opt.data << ": " << measurements.size()
              << " rows exceed the exact-GP cap of " << co.max_gp_rows << " rows for --model "
              << opt.model << " (its factors take 8 N^2 bytes per kernel and N^3 time); "
              << "use --gp inducing (--inducing-points M, default "
              << calib::ResidualModelOptions{}.inducing_points << ": N M^2 time), raise "
              << "--max-gp-rows N (0: no cap) or use --model parametric\n";
    return std::nullopt;
  }
  const bool position_only = measurements.front().position_only;
  std::string outputs =
      opt.outputs.empty() ? (position_only ? "position" : "position-rotation") : opt.outputs;
  if (position_only && outputs != "position") {
    std::cerr << "twincal: error: --outputs " << outputs
              << ": the log is position-only; use --outputs position\n";
    return std::nullopt;
  }
  co.residual.outputs = outputs == "position" ? calib::ResidualOutputs::kPosition
                        : outputs == "position-quaternion"
                            ? calib::ResidualOutputs::kPositionQuaternion
                            : calib::ResidualOutputs::kPositionRotation;
  co.budget = static_cast<int>(measurements.size());
  for (const std::string& t : opt.physics) {
    calib::PhysicalTerms& p = co.parametric.physics;
    (t == "joint_compliance" ? p.joint_compliance
     : t == "link_bending"   ? p.link_bending
     : t == "payload"        ? p.payload
                             : p.backlash) = true;
  }
  const int m = co.residual.inducing_points, f = co.residual.fit_max_rows, cap = co.max_gp_rows;
  if (!exact && f == 0) {
    std::cerr << "twincal: error: --fit-rows 0 (all rows) needs --gp exact: with --gp inducing "
                 "the hyperparameters are fitted by an exact GP on --fit-rows strided rows\n";
    return std::nullopt;
  }
  if (!exact && cap > 0 && (m > cap || f > cap)) {
    std::cerr << "twincal: error: --inducing-points " << m << " and --fit-rows " << f
              << " must be at most --max-gp-rows " << cap
              << " (an m x m factor and an exact fit on that many rows)\n";
    return std::nullopt;
  }
  std::string why;
  if (!co.IsValid(&why)) {
    std::cerr << "twincal: error: " << why << "\n";
    return std::nullopt;
  }
  const double need = OfflineGpBytes(co, measurements.size());
  if (need > AvailableMemoryBytes()) {
    std::cerr << "twincal: error: " << opt.data << ": a GP over " << measurements.size()
              << " rows would need about " << FormatBytes(need) << " of memory, more than the "
              << FormatBytes(AvailableMemoryBytes()) << " available\n";
    return std::nullopt;
  }
  return co;
}

// Fits, writes model.yaml (and corrected.urdf for a parametric part) to --out and prints the
// summary JSON.
int FitAndWrite(const CalibrateArgs& opt, const kinematics::RobotModel& robot,
                const std::vector<calib::Measurement>& measurements,
                const calib::CalibratorOptions& co) {
  calib::Calibrator calibrator(robot, co);
  const calib::OfflineFitSummary fit = calibrator.FitOffline(measurements);
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) {
    std::cerr << "twincal: error: --out: cannot create " << opt.out << ": " << ec.message() << "\n";
    return kExitBadInput;
  }
  const std::string model_path = (fs::path(opt.out) / "model.yaml").string();
  calib::SaveCorrectedModel(calibrator, model_path);
  nlohmann::json j;
  const auto [rms_p, rms_r] = FitRms(calibrator, measurements);
  j["measurements"] = measurements.size();
  j["model"] = opt.model;
  j["fit_rms_position_m"] = rms_p;
  j["fit_rms_rotation_rad"] = rms_r;
  j["fit"] = {{"rows", fit.rows},
              {"parametric_steps", ParametricStepsJson(fit.parametric_steps)},
              {"hyperparameter_fits",
               {{"run", fit.hyperparameter_fits.run},
                {"failed", fit.hyperparameter_fits.failed},
                {"last_failure", fit.hyperparameter_fits.last_failure}}},
              {"message", fit.message}};
  if (co.model != calib::ModelKind::kParametric) {
    const int n = static_cast<int>(measurements.size());
    const bool inducing = co.residual.approximation == calib::GpApproximation::kInducing;
    const int fit_rows =
        co.residual.fit_max_rows == 0 ? n : std::min(n, co.residual.fit_max_rows);
    const int coarse = co.residual.fit.coarse_rows;  // the starts' rows (hyperparameter_fit.h)
    j["gp"] = {
        {"approximation", inducing ? "inducing" : "exact"},
        {"shared_kernel", co.residual.gp.shared_kernel},
        {"fit_rows", fit_rows},
        {"coarse_rows", coarse > 0 && fit_rows >= 3 * coarse ? coarse : 0}};
    if (inducing) {
      j["gp"]["inducing_points"] = std::min(n, co.residual.inducing_points);
      j["gp"]["inducing_selection"] = calib::ToString(co.residual.inducing_selection);
    }
  }
  j["model_file"] = model_path;
  if (co.model != calib::ModelKind::kNonparametric) {
    const std::string urdf = (fs::path(opt.out) / "corrected.urdf").string();
    kinematics::WriteFileAtomically(
        urdf, calib::ExportCalibratedUrdf(calibrator.parametric(),
                                          calib::UncarriedTerms(calibrator.estimate())));
    j["corrected_urdf"] = urdf;
    j["parametric"] = ParametricJson(calibrator.estimate());
  }
  std::cout << j.dump(2) << "\n";
  return kExitOk;
}

}  // namespace

CommandRunner RegisterCalibrate(CLI::App* app) {
  auto opt = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app->add_subcommand(
      "calibrate", "Calibrate a robot offline from recorded measurements (CSV); writes the model");
  AddRobotOptions(cmd, &opt->robot);
  cmd->add_option("--data", opt->data, "Measurement CSV (docs/calibration.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--model", opt->model, "parametric | nonparametric | hybrid")
      ->check(CLI::IsMember({"parametric", "nonparametric", "hybrid"}));
  cmd->add_option("--outputs", opt->outputs,
                  "Residual outputs: position-rotation | position-quaternion | position "
                  "(default: position for a position-only log, else position-rotation)")
      ->check(CLI::IsMember({"position-rotation", "position-quaternion", "position"}));
  cmd->add_option("--physics", opt->physics,
                  "Physical terms the parametric step estimates, comma-separated: "
                  "joint_compliance, link_bending, payload, backlash (docs/calibration.md)")
      ->delimiter(',')
      ->check(CLI::IsMember({"joint_compliance", "link_bending", "payload", "backlash"}));
  cmd->add_option("--out", opt->out, "Output folder (created)");
  cmd->add_option("--max-gp-rows", opt->max_gp_rows,
                  "Most measurements a hybrid or nonparametric model fits with its exact GP "
                  "(memory 8 N^2 bytes per kernel, time N^3); 0: no cap")
      ->check(IntegerIn(0, std::numeric_limits<int>::max()));
  cmd->add_option("--gp", opt->gp,
                  "Residual GP of a hybrid or nonparametric model: exact (default; at most "
                  "--max-gp-rows rows) | inducing (inducing points, N M^2 time; offline only)")
      ->check(CLI::IsMember({"exact", "inducing"}));
  cmd->add_option("--inducing-points", opt->residual.inducing_points,
                  "M, inducing points of --gp inducing (default 1000)")
      ->check(IntegerIn(1, static_cast<long long>(calib::kMaxModelMeasurements)));
  cmd->add_option("--inducing-selection", opt->inducing_selection,
                  "How --gp inducing picks its M rows: strided (default; the rows i N / M) | "
                  "pivoted-cholesky (greedy, each the row the others represent worst; N M^2 "
                  "more time, closer to the exact GP)")
      ->check(CLI::IsMember({"strided", "pivoted-cholesky"}));
  cmd->add_flag("--shared-kernel", opt->residual.gp.shared_kernel,
                "One kernel (one factorisation) for every residual output instead of one per "
                "output: 1/P of the GP's time and memory (docs/calibration.md)");
  cmd->add_option("--fit-rows", opt->residual.fit_max_rows,
                  "Most rows the hyperparameter fit uses, evenly strided (default 1000; 0: all, "
                  "exact GP only)")
      ->check(IntegerIn(0, static_cast<long long>(calib::kMaxModelMeasurements)));
  cmd->add_option("--coarse-rows", opt->residual.fit.coarse_rows,
                  "With --fit-rows F >= 3 C, the hyperparameter fit's starts run on C strided "
                  "rows first and F rows only polish each (default 300; 0: every start on F)")
      ->check(IntegerIn(0, static_cast<long long>(calib::kMaxModelMeasurements)));
  return [opt, cmd]() {
    opt->inducing_points_given = cmd->count("--inducing-points") > 0;
    opt->inducing_selection_given = cmd->count("--inducing-selection") > 0;
    const kinematics::RobotModel robot = LoadRobotFromArgs(opt->robot, /*require_meshes=*/false);
    const auto measurements = calib::LoadMeasurementsCsv(opt->data, robot.num_joints());
    if (!CheckLog(*opt, robot, measurements)) return kExitBadInput;
    const std::optional<calib::CalibratorOptions> co = CalibratorOptionsFor(*opt, measurements);
    if (!co) return kExitBadInput;
    return FitAndWrite(*opt, robot, measurements, *co);
  };
}

CommandRunner RegisterPredict(CLI::App* app) {
  struct Options {
    std::string model, q;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "predict", "Corrected tool pose of a calibrated model (model.yaml) as JSON lines");
  cmd->add_option("--model", opt->model, "Model file written by run or calibrate")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--q", opt->q, "Joint values \"q1 q2 ...\", or - for one per line on stdin")
      ->required();
  return [opt]() {
    const calib::CorrectedModel model = calib::CorrectedModel::Load(opt->model);
    std::optional<Eigen::Vector4d> previous;
    // One batched GP prediction per batch of lines: per pose, an inducing model's variance
    // costs two m x m triangular solves, far cheaper as one blocked solve.
    constexpr int kPredictBatch = 512;
    return ForEachConfigurationBatch(
        opt->q, model.base_model(), "--q", kPredictBatch,
        [&](const std::vector<Eigen::VectorXd>& qs) {
          Eigen::MatrixXd Q(model.num_joints(), static_cast<Eigen::Index>(qs.size()));
          for (size_t k = 0; k < qs.size(); ++k) Q.col(static_cast<Eigen::Index>(k)) = qs[k];
          const std::vector<calib::CorrectedPose> poses = model.PredictMany(Q);
          for (size_t k = 0; k < qs.size(); ++k) {
            const calib::CorrectedPose& p = poses[k];
            nlohmann::json j = PoseJson(p.X_meas_tool, true, &previous);
            j["q"] = std::vector<double>(qs[k].data(), qs[k].data() + qs[k].size());
            j["residual_stddev"] =
                std::vector<double>(p.stddev.data(), p.stddev.data() + p.stddev.size());
            std::cout << j.dump() << "\n";
          }
        });
  };
}

}  // namespace twincal::app
