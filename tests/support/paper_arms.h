// SPDX-License-Identifier: MIT
// The paper's three arms (Das and Burdick, Table I and section IV-A) written out
// independently of the shipped files, and the paper's DH transform (its equation 1).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

namespace twincal::testing {

struct PaperDh {
  double d, a, alpha;
};

struct PaperArm {
  std::string name;  // file stem under urdf/
  std::vector<PaperDh> rows;
};

inline std::vector<PaperArm> PaperArms() {
  const double h = M_PI / 2;
  return {
      {"planar2r", {{0, 1, 0}, {0, 1, 0}}},
      {"wam7",
       {{0, 0, -h},
        {0, 0, h},
        {0.55, 0.045, -h},
        {0, -0.045, h},
        {0.3, 0, -h},
        {0, 0, h},
        {0.06, 0, 0}}},
      {"oceanwaters6",
       {{0, 0.16, h},
        {0, 0.37, 0},
        {0, 0.05, M_PI},
        {-0.15, 0.463, 0},
        {0, -0.238, 0},
        {0, 0.225, h}}},
  };
}

/// The paper's equation (1): {}^{i-1}T_i for joint angle theta.
inline Eigen::Matrix4d PaperDhTransform(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha),
               sa = std::sin(alpha);
  Eigen::Matrix4d T;
  T << ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st, 0, sa, ca, d, 0, 0, 0, 1;
  return T;
}

/// The paper's equation (2) with the tool frame at the last DH frame.
inline Eigen::Isometry3d PaperFk(const PaperArm& arm, const Eigen::VectorXd& theta) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (size_t i = 0; i < arm.rows.size(); ++i) {
    T = T * PaperDhTransform(theta[i], arm.rows[i].d, arm.rows[i].a, arm.rows[i].alpha);
  }
  Eigen::Isometry3d X;
  X.matrix() = T;
  return X;
}

}  // namespace twincal::testing
