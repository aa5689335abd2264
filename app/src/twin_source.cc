// SPDX-License-Identifier: MIT
// The Bullet twin (twincal::twin::Twin) as a calib::MeasurementSource: the calibrator gets
// the sensor's report only; the twin's truth serves the hold-out test set.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim_source.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/twin/twin.h"

namespace twincal::app {
namespace {

// The scenario's distortions, sensor and environment in the twin's own options.
twin::TwinOptions ToTwinOptions(const Scenario& s, const kinematics::RobotModel& nominal) {
  twin::TwinOptions o;
  const int n = nominal.num_joints();
  const auto& g = s.distortions.geometric;
  if (g.mode != GeometricDistortion::Mode::kNone) {
    if (!nominal.dh())
      throw std::invalid_argument(s.path + ": distortions.geometric: needs a DH robot file");
    o.geometric.parameters = twin::GeometricPerturbation::Parameters::kDh;
    if (g.mode == GeometricDistortion::Mode::kValues) {
      o.geometric.delta.resize(4 * n);
      for (int i = 0; i < n; ++i) o.geometric.delta.segment<4>(4 * i) = g.values[i];
    } else {
      const calib::ParameterBounds b = calib::LoadDhBounds(g.bounds_file, nominal);
      o.geometric.bounds =
          b.upper_delta.unaryExpr([&](double v) { return std::isfinite(v) ? g.scale * v : 0.0; });
    }
  }
  if (!s.distortions.encoder_offsets.empty())
    o.encoder_offsets.values =
        Eigen::Map<const Eigen::VectorXd>(s.distortions.encoder_offsets.data(), n);
  if (s.distortions.bending.enabled) {
    for (int i = 0; i < n; ++i) {
      const double k = s.distortions.bending.stiffness[i];
      if (k <= 0) continue;
      twin::LinkBending b;
      b.link = nominal.bodies()[i + 1].name;
      b.stiffness = k;
      o.bending.push_back(b);
    }
  }
  for (size_t i = 0; i < s.distortions.backlash.size(); ++i) {
    if (s.distortions.backlash[i] <= 0) continue;
    twin::JointBacklash b;
    b.joint = nominal.joints()[i].name;
    b.width = s.distortions.backlash[i];
    o.backlash.push_back(b);
  }
  o.payload.mass = s.distortions.payload.mass;
  o.payload.p_tool_com = s.distortions.payload.p_tool_com;
  o.sensor.kind = s.sensor.position_only ? twin::SensorOptions::Kind::kPosition
                                         : twin::SensorOptions::Kind::kPose;
  o.sensor.sigma_position = s.sensor.sigma_position;
  o.sensor.sigma_rotation = s.sensor.position_only ? 0.0 : s.sensor.sigma_rotation;
  o.sensor.X_meas_base = s.sensor.X_meas_base;
  o.sensor.X_tool_marker = s.sensor.X_tool_marker;
  if (s.environment.ground_height) {
    o.environment.ground = true;
    o.environment.ground_height = *s.environment.ground_height;
  }
  for (size_t i = 0; i < s.environment.keep_out.size(); ++i) {
    const auto& k = s.environment.keep_out[i];
    twin::KeepOutBox b;
    b.name = "keep_out[" + std::to_string(i) + "]";
    b.X_base_box = Eigen::Isometry3d::Identity();
    b.X_base_box.translation() = 0.5 * (k.min + k.max);
    b.size = k.max - k.min;
    o.environment.keep_out.push_back(b);
  }
  o.simulation.gravity = s.environment.gravity;
  if (s.simulation.max_steps > 0) o.simulation.max_steps = s.simulation.max_steps;
  return o;
}

// twin.Measure(q), a pose that does not settle reported as the calibrator's failure to measure.
twin::Measurement Settle(twin::Twin& twin, const Eigen::VectorXd& q) {
  try {
    return twin.Measure(q);
  } catch (const twin::TwinError& e) {
    throw calib::MeasurementFailed(e.what());
  }
}

class TwinSource : public SimulatedSource {
 public:
  TwinSource(const Scenario& s, const kinematics::RobotModel& nominal)
      : twin_(nominal, ToTwinOptions(s, nominal), s.DistortionSeed()),
        truth_(nominal, twin_.options(), s.DistortionSeed()),
        lower_(nominal.LowerLimits()),
        position_only_(s.sensor.position_only),
        sigma_position_(s.sensor.sigma_position),
        sigma_rotation_(s.sensor.position_only ? 0.0 : s.sensor.sigma_rotation) {}

  calib::Measurement Measure(const Eigen::VectorXd& q) override {
    const twin::Measurement t = Settle(twin_, q);
    calib::Measurement m;  // the sensor's report only; the truth stays here
    m.q = q;
    m.X_meas_tool = t.X_tracker_marker_measured;
    m.position_only = t.position_only;
    m.sigma_position = sigma_position_;
    m.sigma_rotation = sigma_rotation_;
    return m;
  }
  bool IsSafe(const Eigen::VectorXd& q, std::string* why) const override {
    const twin::SafetyResult r = twin_.IsSafe(q);
    if (!r.safe && why) *why = r.reason;
    return r.safe;
  }
  // The hold-out truth comes from a second twin with the same distortions, so that scoring
  // draws nothing from the measurement twin's noise stream and leaves its command history
  // alone; each pose is approached from below on every joint (a step of kApproach first),
  // so that a joint with no static load rests on the side a fresh twin starts on (-b/2) and
  // the truth does not depend on the order of the test set.
  Eigen::Isometry3d TruePose(const Eigen::VectorXd& q) override {
    constexpr double kApproach = 1e-3;  // rad or m
    Settle(truth_, (q.array() - kApproach).max(lower_.array()).matrix());
    return Settle(truth_, q).X_tracker_marker_truth;
  }
  // The twin is deterministic in its command sequence (noise stream, settle history): measure
  // the journaled commands again, the failed ones included, and drop the results.
  void Replay(const std::vector<Eigen::VectorXd>& q_done) override {
    for (const auto& q : q_done) {
      try {
        twin_.Measure(q);
      } catch (const twin::TwinError&) {
        // failed when it was commanded, fails again: the same state follows
      }
    }
  }
  std::string Describe() const override {
    std::ostringstream os;
    os << "Bullet twin, " << twin_.num_bullet_links() << " Bullet links";
    if (twin_.geometric_delta().size())
      os << ", DH deltas max |.| " << twin_.geometric_delta().cwiseAbs().maxCoeff();
    (void)position_only_;
    return os.str();
  }

 private:
  twin::Twin twin_;
  twin::Twin truth_;
  Eigen::VectorXd lower_;  // joint lower limits
  bool position_only_;
  double sigma_position_, sigma_rotation_;
};

}  // namespace

std::unique_ptr<SimulatedSource> MakeTwinSource(const Scenario& scenario,
                                                const kinematics::RobotModel& nominal) {
  return std::make_unique<TwinSource>(scenario, nominal);
}

}  // namespace twincal::app
