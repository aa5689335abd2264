// SPDX-License-Identifier: MIT
#include "nonlinear_priors.h"

#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <string>

namespace twincal::calib::internal {

Eigen::VectorXd PriorMean(const Eigen::VectorXd& nominal_geometry, const double* frame,
                          const Eigen::Vector3d& marker, const Eigen::VectorXd& physics_mean,
                          int nphi) {
  Eigen::VectorXd mu(nominal_geometry.size() + kFrameSize + kMarkerSize + nphi);
  mu << nominal_geometry, Eigen::Map<const Eigen::VectorXd>(frame, kFrameSize), marker,
      physics_mean.size() == nphi ? physics_mean : Eigen::VectorXd::Zero(nphi);
  return mu;
}

Eigen::VectorXd PriorSigma(const kinematics::RobotModel& nominal, ParameterSet set,
                           const ParameterBounds& solver_bounds,
                           const NonlinearCalibrationOptions::PriorOptions& o, int nphi) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int P = NumGeometricParameters(nominal, set);
  const int n = nominal.num_joints();
  Eigen::VectorXd sigma(P + kFrameSize + kMarkerSize + nphi);
  if (o.geometry_sigma.size() == P) {
    sigma.head(P) = o.geometry_sigma;
  } else {
    const ParameterBounds& b = o.bounds.size() == P ? o.bounds : solver_bounds;
    const std::vector<std::string> names = GeometricParameterNames(nominal, set);
    const std::vector<bool> offsets = EncoderOffsetEntries(nominal, set);
    for (int i = 0; i < P; ++i) {
      const double width = b.size() == P ? b.upper_delta[i] - b.lower_delta[i] : kInf;
      if (std::isfinite(width)) {
        sigma[i] = width / std::sqrt(12.0);  // uniform on [lo, hi]; +-b gives b / sqrt(3)
        continue;
      }
      const std::string suffix = names[i].substr(names[i].rfind('.') + 1);
      const bool length =
          suffix == "d" || suffix == "a" || suffix == "x" || suffix == "y" || suffix == "z";
      sigma[i] = offsets[i] ? o.encoder_offset_rad : length ? o.length_m : o.angle_rad;
    }
  }
  sigma.segment<3>(P).setConstant(o.X_meas_base_position_m);
  sigma.segment<3>(P + 3).setConstant(o.X_meas_base_rotation_rad);
  sigma.segment<3>(P + kFrameSize).setConstant(o.marker_m);
  const PhysicalLayout lay{n};
  Eigen::VectorXd phys(nphi);
  for (int i = 0; i < n; ++i) {
    phys[lay.joint_compliance(i)] = o.compliance;
    phys[lay.bending(i, 0)] = phys[lay.bending(i, 1)] = o.compliance;
    phys[lay.backlash(i)] = o.backlash_rad;
  }
  phys[lay.payload(0)] = o.payload_mass_kg;
  for (int k = 1; k < 4; ++k) phys[lay.payload(k)] = o.payload_moment_kgm;
  sigma.tail(nphi) = phys;
  return sigma;
}

Eigen::MatrixXd PosteriorCovariance(const std::vector<MeasurementCost*>& costs,
                                    const std::vector<double*>& blocks,
                                    const std::vector<bool>& estimated,
                                    const Eigen::VectorXd& prior_sigma) {
  const int total = static_cast<int>(estimated.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(total, total);
  for (MeasurementCost* cost : costs) {
    Eigen::VectorXd r;
    const Eigen::MatrixXd J = cost->EvaluateStacked(blocks.data(), &r);  // column-major
    H.noalias() += J.transpose() * J;
  }
  std::vector<int> idx;
  for (int i = 0; i < total; ++i) {
    if (estimated[i]) idx.push_back(i);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd Hs(m, m);
  for (Eigen::Index a = 0; a < m; ++a) {
    for (Eigen::Index b = 0; b < m; ++b) Hs(a, b) = H(idx[a], idx[b]);
    const double s = prior_sigma[idx[a]];
    if (std::isfinite(s) && s > 0) Hs(a, a) += 1.0 / (s * s);
  }
  const Eigen::MatrixXd Cs = Hs.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(total, total);
  for (Eigen::Index a = 0; a < m; ++a) {
    for (Eigen::Index b = 0; b < m; ++b) C(idx[a], idx[b]) = Cs(a, b);
  }
  return C;
}

}  // namespace twincal::calib::internal
