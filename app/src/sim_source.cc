// SPDX-License-Identifier: MIT
#include "sim_source.h"

#include <sstream>
#include <stdexcept>

#include "twincal/twin/collision_shapes.h"
#include "twincal/twin/perturbation.h"
#include "twincal/twin/safety_checker.h"

namespace twincal::app {
namespace {

class KinematicSource : public SimulatedSource {
 public:
  KinematicSource(const Scenario& s, const kinematics::RobotModel& nominal)
      : sensor_(CompleteTwinOptions(s).sensor),
        actual_(twin::DrawActualGeometry(nominal, s.twin.geometric, s.twin.encoder_offsets,
                                         s.DistortionSeed())),
        shapes_(actual_.model),
        safety_(actual_.model, shapes_.per_body(), s.twin.environment),
        noise_(s.DistortionSeed()) {}

  calib::Measurement Measure(const Eigen::VectorXd& q) override {
    return SensorMeasurement(q, noise_.Report(sensor_, TruePose(q)), sensor_);
  }

  // The twin's check (Twin::IsSafe): joint limits, then Bullet's narrow phase on the same
  // collision shapes against the same environment, at the actual joint values.
  bool IsSafe(const Eigen::VectorXd& q, std::string* why) const override {
    twin::SafetyResult r{false, actual_.model.CheckLimits(q)};
    if (r.reason.empty()) r = safety_.Check(q + actual_.encoder_offsets);
    if (!r.safe && why) *why = r.reason;
    return r.safe;
  }

  Eigen::Isometry3d TruePose(const Eigen::VectorXd& q) override {
    return sensor_.X_meas_base * actual_.ToolPose(q) * sensor_.X_tool_marker;
  }
  // As the twin: the noise stream advances once per measured command (none fails here).
  void Replay(const std::vector<Eigen::VectorXd>& q_done) override { noise_.Skip(q_done.size()); }
  std::string Describe() const override {
    std::ostringstream os;
    os << "kinematic simulator (FK of the distorted model)";
    os << DescribeGeometricDelta(actual_.geometric_delta, actual_.model.num_joints());
    return os.str();
  }

 private:
  twin::SensorOptions sensor_;
  twin::ActualGeometry actual_;
  twin::BodyShapes shapes_;     // the actual geometry's collision shapes, as the twin's
  twin::SafetyChecker safety_;  // refers to shapes_
  twin::SensorNoise noise_;
};

}  // namespace

const twin::TwinOptions& CompleteTwinOptions(const Scenario& scenario) {
  if (!scenario.robot_checked)
    throw std::logic_error(scenario.path +
                           ": read without its robot (check_robot false): the per-joint "
                           "distortions are missing; a simulator needs LoadScenario(path)");
  return scenario.twin;
}

std::string DescribeGeometricDelta(const Eigen::VectorXd& delta, int num_joints) {
  if (delta.size() == 0) return "";
  std::ostringstream os;
  os << (delta.size() == 4 * num_joints ? ", DH" : ", origin") << " deltas max |.| "
     << delta.cwiseAbs().maxCoeff();
  return os.str();
}

calib::Measurement SensorMeasurement(const Eigen::VectorXd& q,
                                     const Eigen::Isometry3d& X_meas_marker_reported,
                                     const twin::SensorOptions& sensor) {
  calib::Measurement m;
  m.q = q;
  m.X_meas_tool = X_meas_marker_reported;
  m.position_only = sensor.position_only();
  m.sigma_position = sensor.sigma_position;
  m.sigma_rotation = sensor.position_only() ? 0.0 : sensor.sigma_rotation;
  return m;
}

std::unique_ptr<SimulatedSource> MakeKinematicSource(const Scenario& scenario,
                                                     const kinematics::RobotModel& nominal) {
  return std::make_unique<KinematicSource>(scenario, nominal);
}

std::vector<Eigen::VectorXd> ReplayCommands(const calib::RecordedRun& recorded) {
  std::vector<Eigen::VectorXd> q;
  size_t f = 0;
  const auto& failures = recorded.failures;
  for (size_t i = 0; i <= recorded.measurements.size(); ++i) {
    for (; f < failures.size() && failures[f].after == static_cast<int>(i); ++f)
      q.push_back(failures[f].q);
    if (i < recorded.measurements.size()) q.push_back(recorded.measurements[i].q);
  }
  return q;
}

std::unique_ptr<SimulatedSource> MakeSource(const Scenario& scenario,
                                            const kinematics::RobotModel& nominal) {
  if (scenario.simulator == "kinematic") return MakeKinematicSource(scenario, nominal);
  return MakeTwinSource(scenario, nominal);
}

}  // namespace twincal::app
