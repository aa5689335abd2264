// SPDX-License-Identifier: MIT
// Shared pieces of the twin tests: the shipped arms, seeded configurations inside the limits,
// and the same-seed determinism check.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "test_support.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/twin.h"

namespace twincal::twin::testing {

/// urdf/STEM.urdf of the repository, with its meshes required.
inline kinematics::RobotModel LoadArm(const std::string& stem) {
  kinematics::LoadOptions lo;
  lo.require_meshes = true;
  return kinematics::LoadRobot(twincal::testing::DataPath("urdf/" + stem + ".urdf"), lo);
}

/// `count` configurations q_i = fraction * (lower + (upper - lower) u), u uniform in [0, 1),
/// drawn with std::mt19937_64(seed) joint by joint.
inline std::vector<Eigen::VectorXd> Configurations(const kinematics::RobotModel& model, int count,
                                                   std::uint64_t seed, double fraction) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> qs(count, Eigen::VectorXd(model.num_joints()));
  for (auto& q : qs) {
    for (int i = 0; i < q.size(); ++i) {
      const auto& j = model.joints()[i];
      q[i] = fraction * (j.lower + (j.upper - j.lower) * u(rng));
    }
  }
  return qs;
}

/// Two twins with seed 11 give bit-identical measured and true poses at every q; seed 12
/// gives another truth (the distortions are drawn from the seed).
inline void ExpectSameSeedBitIdentical(const kinematics::RobotModel& model,
                                       const TwinOptions& options,
                                       const std::vector<Eigen::VectorXd>& qs) {
  auto run = [&](std::uint64_t seed) {
    Twin twin(model, options, seed);
    std::vector<Eigen::Matrix4d> out;
    for (const Eigen::VectorXd& q : qs) {
      const Measurement m = twin.Measure(q);
      out.push_back(m.X_meas_marker_measured.matrix());
      out.push_back(m.X_base_tool_truth.matrix());
    }
    return out;
  };
  const auto a = run(11), b = run(11), c = run(12);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE((a[i].array() == b[i].array()).all()) << i;
  }
  EXPECT_FALSE((a[1].array() == c[1].array()).all());
}

}  // namespace twincal::twin::testing
