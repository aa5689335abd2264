// SPDX-License-Identifier: MIT
#include "twincal/twin/perturbation.h"

#include <cmath>
#include <stdexcept>

#include "twincal/kinematics/dh_bounds.h"
#include "twincal/kinematics/seed_mixing.h"

namespace twincal::twin {
namespace {

/// Uniform in [-1, 1] from the raw 64-bit stream (same in every process and library).
double UniformSigned(std::mt19937_64* rng) {
  const double u = static_cast<double>((*rng)() >> 11) * 0x1.0p-53;  // [0, 1)
  return 2.0 * u - 1.0;
}

}  // namespace

kinematics::RobotModel PerturbGeometry(const kinematics::RobotModel& nominal,
                                       const GeometricPerturbation& p, std::mt19937_64* rng,
                                       Eigen::VectorXd* applied) {
  CheckValid(p, "geometric.");
  using P = GeometricPerturbation::Parameters;
  kinematics::RobotModel actual = nominal;
  if (applied) applied->resize(0);
  if (p.parameters == P::kNone) return actual;
  const bool dh = p.parameters == P::kDh;
  if (dh && !nominal.dh()) {
    throw std::invalid_argument(
        "geometric.parameters: dh needs a robot with a DH table (load the .dh.yaml), got '" +
        nominal.name() + "' without one");
  }
  const Eigen::VectorXd x0 = dh ? nominal.DhParameters() : nominal.OriginParameters();
  const Eigen::Index size = x0.size();
  Eigen::VectorXd delta;
  if (p.delta.size() > 0) {
    if (p.delta.size() != size) {
      throw std::invalid_argument("geometric.delta: expected " + std::to_string(size) +
                                  " values, got " + std::to_string(p.delta.size()));
    }
    delta = p.delta;
  } else {
    Eigen::VectorXd bounds = p.bounds;
    if (bounds.size() == 0 && !p.bounds_file.empty()) {
      if (!dh) throw std::invalid_argument("geometric.bounds_file: only for parameters: dh");
      // The calibrator's bounds file, by joint name; a theta it does not give is not drawn.
      bounds = kinematics::LoadDhHalfWidths(p.bounds_file, nominal).unaryExpr([](double b) {
        return std::isfinite(b) ? b : 0.0;
      });
    }
    if (bounds.size() != size) {
      throw std::invalid_argument("geometric.bounds: expected " + std::to_string(size) +
                                  " values, got " + std::to_string(bounds.size()));
    }
    delta.resize(size);
    for (Eigen::Index i = 0; i < size; ++i) delta[i] = p.scale * bounds[i] * UniformSigned(rng);
  }
  if (dh) {
    actual.SetDhParameters(x0 + delta);
  } else {
    actual.SetOriginParameters(x0 + delta);
  }
  if (applied) *applied = delta;
  return actual;
}

Eigen::VectorXd ResolveEncoderOffsets(int n, const EncoderOffsets& e, std::mt19937_64* rng) {
  CheckValid(e, "encoder_offsets.");
  if (e.values.size() > 0) {
    if (e.values.size() != n) {
      throw std::invalid_argument("encoder_offsets.values: expected " + std::to_string(n) +
                                  " values, got " + std::to_string(e.values.size()));
    }
    return e.values;
  }
  Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  if (e.bound > 0) {
    for (int i = 0; i < n; ++i) v[i] = e.bound * UniformSigned(rng);
  }
  return v;
}

Eigen::Isometry3d ActualGeometry::ToolPose(const Eigen::VectorXd& q_cmd) const {
  return model.ToolPose(q_cmd + encoder_offsets);
}

ActualGeometry DrawActualGeometry(const kinematics::RobotModel& nominal,
                                  const GeometricPerturbation& geometric,
                                  const EncoderOffsets& encoder_offsets, std::uint64_t seed) {
  std::mt19937_64 rng(kinematics::MixSeed(seed));
  ActualGeometry a;
  a.model = PerturbGeometry(nominal, geometric, &rng, &a.geometric_delta);
  a.encoder_offsets = ResolveEncoderOffsets(nominal.num_joints(), encoder_offsets, &rng);
  return a;
}

SensorNoise::SensorNoise(std::uint64_t seed) : rng_(kinematics::MixSeed(seed ^ 0x5e5e5e5eULL)) {}

// Each Gaussian takes two draws, each report six Gaussians.
constexpr std::uint64_t kDrawsPerGaussian = 2;
constexpr std::uint64_t kGaussiansPerReport = 6;

void SensorNoise::Skip(std::uint64_t reports) {
  rng_.discard(reports * kGaussiansPerReport * kDrawsPerGaussian);
}

double SensorNoise::Gaussian() {
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;          // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

Eigen::Isometry3d SensorNoise::Report(const SensorOptions& sensor,
                                      const Eigen::Isometry3d& X_meas_marker) {
  Eigen::Vector3d n_position, n_rotation;
  for (int k = 0; k < 3; ++k) n_position[k] = Gaussian();
  for (int k = 0; k < 3; ++k) n_rotation[k] = Gaussian();
  return sensor.Report(X_meas_marker, n_position, n_rotation);
}

}  // namespace twincal::twin
