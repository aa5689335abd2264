// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_refresh.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace twincal::calib {
namespace {

// Fit RMS (m) of the previous estimate above which a refresh with physical terms first fits
// the rigid part alone.
constexpr double kRigidFirstAboveM = 1e-3;
// The physical terms correct a rigid fit by millimetres: a rigid fit worse than this (m)
// leaves them at their prior mean (something larger is still wrong).
constexpr double kPhysicsOnlyBelowM = 5e-3;
// A warm-started identification whose fit RMS exceeds kRestartNoiseFactor times what the
// sensor noise alone leaves (sqrt(3) x the median position sigma), and at least
// kRestartFloorM, is tried again from the nominal.
constexpr double kRestartNoiseFactor = 5.0;
constexpr double kRestartFloorM = 1e-5;

double RestartThreshold(const std::vector<Measurement>& measurements) {
  std::vector<double> sigma;
  for (const Measurement& m : measurements) sigma.push_back(m.sigma_position);
  if (sigma.empty()) return kRestartFloorM;
  std::nth_element(sigma.begin(), sigma.begin() + sigma.size() / 2, sigma.end());
  return std::max(kRestartFloorM, kRestartNoiseFactor * std::sqrt(3.0) * sigma[sigma.size() / 2]);
}
// Geometry change (m or rad, largest entry) below which the loads are at their fixed point.
constexpr double kLoadGeometryTolerance = 1e-5;

// Least-squares rigid registration (Kabsch): X minimising sum |X a_i - b_i|^2, for >= 3
// points not on a line; nullopt otherwise. a: base frame, b: measurement frame (m).
std::optional<Eigen::Isometry3d> RegisterPoints(const std::vector<Eigen::Vector3d>& a,
                                                const std::vector<Eigen::Vector3d>& b) {
  const size_t n = a.size();
  if (n < 3) return std::nullopt;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ca += a[i] / static_cast<double>(n);
    cb += b[i] / static_cast<double>(n);
  }
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) H += (a[i] - ca) * (b[i] - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()[1] < 1e-9 * std::max(1.0, svd.singularValues()[0])) return std::nullopt;
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  X.translation() = cb - X.linear() * ca;
  return X;
}

// With a levelled sensor, a base whose tilt the fit puts below this (rad) is taken as level:
// gravity_base as given. A joint whose axis is vertical then stays unloaded (its play on the
// side its last move left, as the twin's), where a tilt of the fit's noise (3e-5 rad on the
// URDF WAM after 100 poses) would load it with torques of a few mN m, inside the side's
// rounding band. Mounts are levelled to about 1 mrad; a machinist's level resolves 0.05.
constexpr double kLevelToleranceRad = 2e-4;

// Gravity in the base frame for a solve that starts from (or found) X_meas_base (m/s^2).
Eigen::Vector3d GravityInBase(const ParametricStepOptions& options,
                              const Eigen::Isometry3d& X_meas_base) {
  if (!options.sensor_level) return options.gravity_base;
  const double g = options.gravity_base.norm();
  const Eigen::Vector3d g_base = X_meas_base.linear().transpose() * Eigen::Vector3d(0, 0, -g);
  const double tilt_rad =
      std::atan2(g_base.cross(options.gravity_base).norm(), g_base.dot(options.gravity_base));
  return tilt_rad < kLevelToleranceRad ? options.gravity_base : g_base;
}

}  // namespace

bool ParametricStepOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  const auto& p = priors;
  const double sigmas[] = {p.length_m,
                           p.angle_rad,
                           p.encoder_offset_rad,
                           p.X_meas_base_position_m,
                           p.X_meas_base_rotation_rad,
                           p.marker_m,
                           p.compliance,
                           p.payload_mass_kg,
                           p.payload_moment_kgm,
                           p.backlash_rad};
  if (max_load_passes < 0)
    os << "max_load_passes must be >= 0, got " << max_load_passes;
  else if (!(huber_delta >= 0) || !std::isfinite(huber_delta))
    os << "huber_delta must be >= 0 (0: squared loss), got " << huber_delta;
  else if (!(payload_guess_mass >= 0) || !std::isfinite(payload_guess_mass) ||
           !payload_guess_p_tool_com.allFinite())
    os << "the payload guess must have a finite mass >= 0 and a finite centre, got mass "
       << payload_guess_mass;
  else if (!(payload_radius_m > 0))
    os << "payload_radius_m must be > 0 (+inf: no bound), got " << payload_radius_m;
  else if (physics.payload && payload_guess_mass > 0 &&
           payload_guess_p_tool_com.norm() > payload_radius_m)
    os << "the payload guess's centre is " << payload_guess_p_tool_com.norm()
       << " m from the tool frame, beyond payload_radius_m = " << payload_radius_m;
  else if (!gravity_base.allFinite())
    os << "gravity_base must be finite";
  else if (!std::all_of(std::begin(sigmas), std::end(sigmas), [](double s) { return s > 0; }))
    os << "prior standard deviations must be > 0";
  if (os.str().empty()) return true;
  if (why) *why = "ParametricStepOptions: " + os.str();
  return false;
}

Eigen::VectorXd PhysicsPriorMean(const kinematics::RobotModel& nominal,
                                 const ParametricStepOptions& options) {
  const PhysicalLayout lay{nominal.num_joints()};
  if (options.physics_prior_mean.size() == lay.size()) return options.physics_prior_mean;
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(lay.size());
  mu[lay.payload(0)] = options.payload_guess_mass;
  mu.segment<3>(lay.payload(1)) = options.payload_guess_mass * options.payload_guess_p_tool_com;
  return mu;
}

ParametricEstimate NominalEstimate(const kinematics::RobotModel& nominal,
                                   const ParametricStepOptions& options) {
  ParametricEstimate e;
  e.model = nominal;
  e.nominal = nominal;
  e.load_model = nominal;
  e.parameter_set = ResolveParameterSet(nominal, ParameterSet::kAuto);
  e.parameter_names = GeometricParameterNames(nominal, e.parameter_set);
  e.nominal_parameters = e.parameters = GetGeometricParameters(nominal, e.parameter_set);
  const int n = nominal.num_joints();
  e.compliance = Eigen::VectorXd::Zero(n);
  e.physics = PhysicsPriorMean(nominal, options);
  e.gravity_base = GravityInBase(options, e.X_meas_base);
  e.beams = BeamGeometry::Of(nominal);
  return e;
}

namespace {

// "termination: message" of a failed solve.
std::string FailureOf(const CalibrationSummary& s) {
  return std::string(ToString(s.termination_type)) + ": " + s.message;
}

// One identification from `previous`; on a failed solve returns `previous` with *failure
// set, on too few measurements returns it with *failure untouched.
ParametricEstimate IdentifyFrom(const kinematics::RobotModel& nominal,
                                const ParametricEstimate& previous,
                                const std::vector<Measurement>& measurements,
                                const ParametricStepOptions& options, bool* ok,
                                std::string* failure) {
  if (ok) *ok = false;
  if (options.method == ParametricStepOptions::Method::kLinearized) {
    LinearCalibrationOptions lo;
    lo.method = LinearCalibrationOptions::Method::kPseudoInverse;
    const LinearCalibrationResult lin = CalibrateLinearized(nominal, measurements, lo);
    if (!lin.summary.IsSolutionUsable()) {
      *failure = FailureOf(lin.summary);
      return previous;
    }
    ParametricEstimate e = NominalEstimate(nominal, options);
    e.model = lin.model;
    e.parameters = lin.parameters;
    e.summary = lin.summary;
    if (ok) *ok = true;
    return e;
  }
  NonlinearCalibrationOptions o;
  o.estimate_encoder_offsets = options.estimate_encoder_offsets;
  o.estimate_X_meas_base = options.estimate_X_meas_base;
  o.estimate_p_tool_marker = options.estimate_p_tool_marker;
  o.huber_delta = options.huber_delta;
  o.payload_radius_m = options.payload_radius_m;
  o.max_iterations = 50;
  o.physics = options.physics;
  o.gravity_base = options.gravity_base;
  o.priors = options.priors;
  o.priors.enabled = options.use_priors;
  o.physics_prior_mean = PhysicsPriorMean(nominal, options);
  // Warm start from the previous estimate (priors stay on the nominal).
  o.geometry_initial = previous.parameters;
  o.X_meas_base_initial = previous.X_meas_base;
  o.p_tool_marker_initial = previous.p_tool_marker;
  o.physics_initial = previous.physics;
  // Loads on the best geometry known so far (the nominal's until a first fit).
  o.load_model = previous.model;
  if (!options.use_priors) {
    int residuals = 0;
    for (const Measurement& m : measurements) residuals += m.position_only ? 3 : 6;
    int unknowns = NumGeometricParameters(nominal, o.parameter_set) +
                   (o.estimate_X_meas_base ? 6 : 0) + (o.estimate_p_tool_marker ? 3 : 0);
    for (const bool b : PhysicalParameterMask(nominal, o.physics)) unknowns += b;
    if (residuals < 2 * unknowns) return previous;
  }
  // Physical terms are small corrections of a rigid fit: while the rigid part is still far
  // off (the first refreshes, an unknown tracker placement), fit it first with the physical
  // terms held, then everything from there. Started together, the bilinear terms (payload
  // times compliance) wander to a distant minimum (WAM, tracker 1.6 m away: 0.27 m fit RMS).
  const bool previous_good =
      previous.summary.IsSolutionUsable() && previous.summary.rms_position < kRigidFirstAboveM;
  // An unknown tracker placement far from the initial guess: register the measured points
  // on the current model's first (closed form), so that Gauss-Newton starts in the right
  // basin; a few points determine it.
  if (o.estimate_X_meas_base && !previous_good) {
    std::vector<Eigen::Vector3d> a, b;
    for (const Measurement& m : measurements) {
      a.push_back(previous.model.ToolPose(m.q) * previous.p_tool_marker);
      b.push_back(m.X_meas_tool.translation());
    }
    if (const auto X = RegisterPoints(a, b)) o.X_meas_base_initial = *X;
  }
  if (o.physics.any() && !previous_good) {
    NonlinearCalibrationOptions rigid = o;
    rigid.physics = PhysicalTerms{};
    rigid.physics_initial = PhysicsPriorMean(nominal, options);
    const ParametricEstimate first = CalibrateNonlinear(nominal, measurements, rigid);
    if (first.summary.IsSolutionUsable()) {
      o.geometry_initial = first.parameters;
      o.X_meas_base_initial = first.X_meas_base;
      o.p_tool_marker_initial = first.p_tool_marker;
      o.physics_initial = rigid.physics_initial;
      if (first.summary.rms_position > kPhysicsOnlyBelowM) {
        if (ok) *ok = true;
        return first;
      }
    }
  }
  o.gravity_base = GravityInBase(options, o.X_meas_base_initial);
  ParametricEstimate r = CalibrateNonlinear(nominal, measurements, o);
  if (!r.summary.IsSolutionUsable()) {
    *failure = FailureOf(r.summary);
    return previous;
  }
  // The loads were computed on o.load_model; solve again on the geometry just found until it
  // stops moving (a few passes: the loads depend on the geometry to first order only through
  // the centres of mass and the beams).
  Eigen::VectorXd load_parameters = GetGeometricParameters(*o.load_model, r.parameter_set);
  for (int pass = 0; o.physics.any() && pass < options.max_load_passes; ++pass) {
    const Eigen::Vector3d gravity_found = GravityInBase(options, r.X_meas_base);
    const double gravity_moved_rad =
        (gravity_found - o.gravity_base).norm() / std::max(o.gravity_base.norm(), 1e-12);
    if ((r.parameters - load_parameters).cwiseAbs().maxCoeff() <= kLoadGeometryTolerance &&
        gravity_moved_rad <= kLoadGeometryTolerance)
      break;
    o.gravity_base = gravity_found;
    o.load_model = r.model;
    load_parameters = r.parameters;
    o.geometry_initial = r.parameters;
    o.X_meas_base_initial = r.X_meas_base;
    o.p_tool_marker_initial = r.p_tool_marker;
    o.physics_initial = r.physics;
    ParametricEstimate again = CalibrateNonlinear(nominal, measurements, o);
    if (!again.summary.IsSolutionUsable()) break;
    r = std::move(again);
  }
  // The warm start carries the basin of the physical terms from refresh to refresh, and an
  // early fit on few poses can pick a distant one (a lander run: 0.04 kg of payload with first
  // moments of 0.2 kg m from measurement 20 on, where the arm carries none; 111 um hold-out
  // error). Solve once more from the same geometry with the physical terms at their prior
  // mean, on the same loads; keep the lower MAP cost.
  if (o.physics.any() && options.restart_physics) {
    o.geometry_initial = r.parameters;
    o.X_meas_base_initial = r.X_meas_base;
    o.p_tool_marker_initial = r.p_tool_marker;
    o.physics_initial = PhysicsPriorMean(nominal, options);
    ParametricEstimate again = CalibrateNonlinear(nominal, measurements, o);
    if (again.summary.IsSolutionUsable() && again.summary.final_cost < r.summary.final_cost)
      r = std::move(again);
  }
  if (ok) *ok = true;
  return r;
}

}  // namespace

ParametricEstimate IdentifyParametric(const kinematics::RobotModel& nominal,
                                      const ParametricEstimate& previous,
                                      const std::vector<Measurement>& measurements,
                                      const ParametricStepOptions& options, bool* ok,
                                      std::string* failure) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("IdentifyParametric: " + why);
  std::string failed;
  bool ok_warm = false;
  ParametricEstimate r = IdentifyFrom(nominal, previous, measurements, options, &ok_warm, &failed);
  // A warm start that ends far above the sensor's noise may sit in the basin an early, poorly
  // conditioned fit fell into (wam7_real seed 7, an unknown tracker placement: 35 mm fit RMS
  // from measurement 20 on, where a start from the nominal reaches 20 um). Start once more
  // from the nominal, with a fresh registration of the tracker frame; keep the better fit.
  const bool from_nominal = previous.summary.num_measurements == 0;
  if (options.method == ParametricStepOptions::Method::kNonlinear && !from_nominal &&
      (!ok_warm || r.summary.rms_position > RestartThreshold(measurements))) {
    bool ok_fresh = false;
    ParametricEstimate fresh = IdentifyFrom(nominal, NominalEstimate(nominal, options),
                                            measurements, options, &ok_fresh, &failed);
    if (ok_fresh && (!ok_warm || fresh.summary.rms_position < r.summary.rms_position)) {
      r = std::move(fresh);
      ok_warm = true;
    }
  }
  if (ok) *ok = ok_warm;
  if (failure) *failure = ok_warm ? std::string() : failed;
  return r;
}

kinematics::RobotModel FoldedModel(const ParametricEstimate& e) {
  if (e.X_meas_base.isApprox(Eigen::Isometry3d::Identity(), 0.0) && e.p_tool_marker.isZero(0)) {
    return e.model;
  }
  kinematics::RobotModel folded = e.model;
  Eigen::VectorXd p = folded.OriginParameters();
  const Eigen::Isometry3d X_first = e.X_meas_base * folded.joints().front().Origin();
  p.segment<3>(0) = X_first.translation();
  p.segment<3>(3) = kinematics::RpyFromRotation(X_first.linear());
  Eigen::Isometry3d X_tool = folded.X_last_tool();
  X_tool.translate(e.p_tool_marker);
  const int t = kinematics::RobotModel::kParamsPerJoint * folded.num_joints();
  p.segment<3>(t) = X_tool.translation();
  p.segment<3>(t + 3) = kinematics::RpyFromRotation(X_tool.linear());
  folded.SetOriginParameters(p);
  return folded;
}

}  // namespace twincal::calib
