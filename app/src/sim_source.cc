// SPDX-License-Identifier: MIT
#include "sim_source.h"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "twincal/calib/parameter_bounds.h"

namespace twincal::app {
namespace {

class KinematicSource : public SimulatedSource {
 public:
  KinematicSource(const Scenario& s, const kinematics::RobotModel& nominal)
      : sensor_(s.sensor), env_(s.environment), seed_(s.SensorSeed()), actual_(nominal) {
    const int n = nominal.num_joints();
    const auto& g = s.distortions.geometric;
    if (g.mode != GeometricDistortion::Mode::kNone) {
      if (!nominal.dh())
        throw std::invalid_argument(s.path +
                                    ": distortions.geometric: needs a robot with a DH table");
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(4 * n);
      if (g.mode == GeometricDistortion::Mode::kValues) {
        for (int i = 0; i < n; ++i) delta.segment<4>(4 * i) = g.values[i];
      } else {
        const calib::ParameterBounds b = calib::LoadDhBounds(g.bounds_file, nominal);
        std::mt19937_64 rng(s.DistortionSeed());
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        for (int i = 0; i < 4 * n; ++i) {
          const double half = std::isfinite(b.upper_delta[i]) ? b.upper_delta[i] : 0.0;
          delta[i] = g.scale * half * u(rng);
        }
      }
      actual_.SetDhParameters(nominal.DhParameters() + delta);
      delta_ = delta;
    }
    if (!s.distortions.encoder_offsets.empty()) {
      // The actual angle is the command plus the offset: a theta offset (revolute) or a d
      // offset (prismatic) in DH, or the joint's own offset otherwise.
      Eigen::VectorXd off =
          Eigen::Map<const Eigen::VectorXd>(s.distortions.encoder_offsets.data(), n);
      if (actual_.dh()) {
        Eigen::VectorXd p = actual_.DhParameters();
        for (int i = 0; i < n; ++i) {
          const bool prismatic = actual_.joints()[i].type == kinematics::JointType::kPrismatic;
          p[4 * i + (prismatic ? 0 : 3)] += off[i];
        }
        actual_.SetDhParameters(p);
      } else {
        Eigen::VectorXd p = actual_.OriginParameters();
        for (int i = 0; i < n; ++i) p[kinematics::RobotModel::kParamsPerJoint * i + 6] += off[i];
        actual_.SetOriginParameters(p);
      }
    }
  }

  calib::Measurement Measure(const Eigen::VectorXd& q) override {
    calib::Measurement m;
    m.q = q;
    m.X_meas_tool = AddSensorNoise(TruePose(q), sensor_, seed_, next_index_++);
    m.position_only = sensor_.position_only;
    m.sigma_position = sensor_.sigma_position;
    m.sigma_rotation = sensor_.position_only ? 0.0 : sensor_.sigma_rotation;
    return m;
  }

  bool IsSafe(const Eigen::VectorXd& q, std::string* why) const override {
    std::vector<Eigen::Isometry3d> X;
    actual_.FramePoses(q, &X);
    constexpr int kSamples = 8;
    for (size_t i = 1; i < X.size(); ++i) {
      for (int k = 0; k <= kSamples; ++k) {
        const double t = static_cast<double>(k) / kSamples;
        const Eigen::Vector3d p = (1 - t) * X[i - 1].translation() + t * X[i].translation();
        if (env_.ground_height && p.z() < *env_.ground_height && i > 1) {
          if (why) *why = "below the ground plane (frame " + std::to_string(i) + ")";
          return false;
        }
        for (size_t b = 0; b < env_.keep_out.size(); ++b) {
          const auto& box = env_.keep_out[b];
          if ((p.array() > box.min.array()).all() && (p.array() < box.max.array()).all()) {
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
  void Replay(const std::vector<Eigen::VectorXd>& q_done) override {
    next_index_ = static_cast<int>(q_done.size());
  }
  std::string Describe() const override {
    std::ostringstream os;
    os << "kinematic simulator (FK of the distorted model)";
    if (delta_.size()) os << ", DH deltas max |.| " << delta_.cwiseAbs().maxCoeff();
    return os.str();
  }

 private:
  SensorSpec sensor_;
  EnvironmentSpec env_;
  std::uint64_t seed_;
  kinematics::RobotModel actual_;
  Eigen::VectorXd delta_;
  int next_index_ = 0;
};

}  // namespace

Eigen::Isometry3d AddSensorNoise(const Eigen::Isometry3d& X, const SensorSpec& sensor,
                                 std::uint64_t seed, int index) {
  if (sensor.sigma_position == 0 && sensor.sigma_rotation == 0) return X;
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index)};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector3d dp, dr;
  for (int i = 0; i < 3; ++i) dp[i] = sensor.sigma_position * n01(rng);
  for (int i = 0; i < 3; ++i) dr[i] = sensor.sigma_rotation * n01(rng);
  Eigen::Isometry3d Y = X;
  Y.translation() += dp;
  if (!sensor.position_only && dr.norm() > 0)
    Y.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix() * X.linear();
  return Y;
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
