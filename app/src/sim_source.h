// SPDX-License-Identifier: MIT
// The simulated arm behind a run, as the calibrator sees it (calib::MeasurementSource: only
// what the sensor reports) plus the truth, which only the hold-out test set may use.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "scenario.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/measurement_source.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::app {

class SimulatedSource : public calib::MeasurementSource {
 public:
  /// Noise-free pose of the tracked marker in the measurement frame at command q: the
  /// hold-out truth. Never handed to the calibrator. Throws calib::MeasurementFailed when
  /// the simulator has no settled pose at q.
  virtual Eigen::Isometry3d TruePose(const Eigen::VectorXd& q) = 0;
  /// A resumed run: brings the simulator to the state it had after commanding `q_done` (the
  /// journaled commands, measured and failed, in order: ReplayCommands) without reporting
  /// anything, so that the measurements that follow equal those of an uninterrupted run
  /// (noise streams, settle history).
  virtual void Replay(const std::vector<Eigen::VectorXd>& q_done) = 0;
  /// A one-line description (simulator, distortions), for results.json.
  virtual std::string Describe() const = 0;
};

/// The commands of a resumed run in the order they were given: the failed poses journaled
/// after i measurements come before measurement i.
std::vector<Eigen::VectorXd> ReplayCommands(const calib::RecordedRun& recorded);

/// The kinematic simulator, the Bullet twin's rigid fast path: FK of the arm the twin draws
/// (twin::DrawActualGeometry: the same geometric errors and encoder offsets for the same seed)
/// seen through the twin's sensor model and noise stream (twin::SensorNoise), so that on a
/// rigid arm it reports what the twin reports, up to Bullet's rounding. Safety is the twin's
/// check (twin::SafetyChecker on the same collision shapes and environment), so both refuse
/// the same poses.
std::unique_ptr<SimulatedSource> MakeKinematicSource(const Scenario& scenario,
                                                     const kinematics::RobotModel& nominal);

/// The Bullet twin (twin/) behind the same interface. Throws std::runtime_error when this
/// build has no twin.
std::unique_ptr<SimulatedSource> MakeTwinSource(const Scenario& scenario,
                                                const kinematics::RobotModel& nominal);

/// The simulator the scenario names.
std::unique_ptr<SimulatedSource> MakeSource(const Scenario& scenario,
                                            const kinematics::RobotModel& nominal);

/// scenario.twin, for a simulator. Throws std::logic_error for a scenario read without its
/// robot (LoadScenario with check_robot false): its per-joint distortions are not in it.
const twin::TwinOptions& CompleteTwinOptions(const Scenario& scenario);

/// ", DH deltas max |.| X" or ", origin deltas max |.| X" for a simulator's Describe: the
/// largest geometric error it drew (size 4 n: DH, else origin; m or rad), "" for none.
std::string DescribeGeometricDelta(const Eigen::VectorXd& delta, int num_joints);

/// What the calibrator gets of a sensor report at command q: the reported pose and the
/// sensor's kind and sigmas (no rotation sigma for a position sensor).
calib::Measurement SensorMeasurement(const Eigen::VectorXd& q,
                                     const Eigen::Isometry3d& X_meas_marker_reported,
                                     const twin::SensorOptions& sensor);

}  // namespace twincal::app
