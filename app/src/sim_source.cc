// SPDX-License-Identifier: MIT
#include "sim_source.h"

#include <sstream>
#include <stdexcept>

#include "twincal/twin/perturbation.h"

namespace twincal::app {
namespace {

class KinematicSource : public SimulatedSource {
 public:
  KinematicSource(const Scenario& s, const kinematics::RobotModel& nominal)
      : sensor_(CompleteTwinOptions(s).sensor),
        environment_(s.twin.environment),
        actual_(twin::DrawActualGeometry(nominal, s.twin.geometric, s.twin.encoder_offsets,
                                         s.DistortionSeed())),
        noise_(s.DistortionSeed()) {}

  calib::Measurement Measure(const Eigen::VectorXd& q) override {
    return SensorMeasurement(q, noise_.Report(sensor_, TruePose(q)), sensor_);
  }

  bool IsSafe(const Eigen::VectorXd& q, std::string* why) const override {
    std::vector<Eigen::Isometry3d> X;
    actual_.model.FramePoses(q + actual_.encoder_offsets, &X);
    constexpr int kSamples = 8;
    for (size_t i = 1; i < X.size(); ++i) {
      for (int k = 0; k <= kSamples; ++k) {
        const double t = static_cast<double>(k) / kSamples;
        const Eigen::Vector3d p = (1 - t) * X[i - 1].translation() + t * X[i].translation();
        if (environment_.ground && p.z() < environment_.ground_height && i > 1) {
          if (why) *why = "below the ground plane (frame " + std::to_string(i) + ")";
          return false;
        }
        for (size_t b = 0; b < environment_.keep_out.size(); ++b) {
          const twin::KeepOutBox& box = environment_.keep_out[b];
          const Eigen::Vector3d p_box = box.X_base_box.inverse() * p;
          if ((p_box.cwiseAbs().array() < 0.5 * box.size.array()).all()) {
            if (why) *why = "inside keep-out box " + std::to_string(b);
            return false;
          }
        }
      }
    }
    return true;
  }

  Eigen::Isometry3d TruePose(const Eigen::VectorXd& q) override {
    return sensor_.X_meas_base * actual_.ToolPose(q) * sensor_.X_tool_marker;
  }
  // As the twin: the noise stream advances once per measured command (none fails here).
  void Replay(const std::vector<Eigen::VectorXd>& q_done) override {
    for (const auto& q : q_done) noise_.Report(sensor_, TruePose(q));
  }
  std::string Describe() const override {
    std::ostringstream os;
    os << "kinematic simulator (FK of the distorted model)";
    if (actual_.geometric_delta.size())
      os << ", DH deltas max |.| " << actual_.geometric_delta.cwiseAbs().maxCoeff();
    return os.str();
  }

 private:
  twin::SensorOptions sensor_;
  twin::EnvironmentOptions environment_;
  twin::ActualGeometry actual_;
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
