// SPDX-License-Identifier: MIT
// The Bullet twin (twincal::twin::Twin) as a calib::MeasurementSource: the calibrator gets
// the sensor's report only; the twin's truth serves the hold-out test set.
#include <sstream>

#include "sim_source.h"
#include "twincal/twin/twin.h"

namespace twincal::app {
namespace {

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
      : twin_(nominal, CompleteTwinOptions(s), s.DistortionSeed()),
        truth_(nominal, twin_.options(), s.DistortionSeed()),
        lower_(nominal.LowerLimits()) {}

  calib::Measurement Measure(const Eigen::VectorXd& q) override {
    const twin::Measurement t = Settle(twin_, q);
    // the sensor's report only; the truth stays here
    return SensorMeasurement(q, t.X_meas_marker_measured, twin_.options().sensor);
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
    return Settle(truth_, q).X_meas_marker_truth;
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
    os << DescribeGeometricDelta(twin_.geometric_delta(), twin_.nominal_model().num_joints());
    return os.str();
  }

 private:
  twin::Twin twin_;
  twin::Twin truth_;
  Eigen::VectorXd lower_;  // joint lower limits
};

}  // namespace

std::unique_ptr<SimulatedSource> MakeTwinSource(const Scenario& scenario,
                                                const kinematics::RobotModel& nominal) {
  return std::make_unique<TwinSource>(scenario, nominal);
}

}  // namespace twincal::app
