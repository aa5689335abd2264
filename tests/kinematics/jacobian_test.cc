// SPDX-License-Identifier: MIT
// Analytic Jacobians (joint, origin parameters, DH parameters) against central finite
// differences of the pose error.
#include <gtest/gtest.h>

#include <random>

#include "paper_arms.h"
#include "test_support.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::kinematics {
namespace {

constexpr double kStep = 1e-6;               // central-difference step, rad or m
constexpr double kJacobianTolerance = 1e-8;  // O(step^2) truncation plus rounding / step
constexpr int kNumConfigurations = 50;
constexpr uint64_t kSeed = 99;

// d PoseError(f(x + h e_k), f(x)) / dx_k by central differences.
template <typename PoseOf>
Eigen::MatrixXd NumericJacobian(const Eigen::VectorXd& x, PoseOf pose_of) {
  const Eigen::Isometry3d X0 = pose_of(x);
  Eigen::MatrixXd J(6, x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    Eigen::VectorXd xp = x, xm = x;
    xp[k] += kStep;
    xm[k] -= kStep;
    J.col(k) = (PoseError(pose_of(xp), X0) - PoseError(pose_of(xm), X0)) / (2 * kStep);
  }
  return J;
}

std::vector<RobotModel> Models() {
  std::vector<RobotModel> models;
  for (const auto& arm : testing::PaperArms()) {
    models.push_back(LoadRobot(testing::DataPath("urdf/" + arm.name + ".dh.yaml")));
    models.push_back(LoadRobot(testing::DataPath("urdf/" + arm.name + ".urdf")));
  }
  // A DH robot with a prismatic joint, non-zero offsets and base/tool transforms.
  DhTable t;
  t.rows = {{"r1", JointType::kRevolute, 0.3, 0.1, 0.4, 0.2, -3, 3, 0, 0},
            {"p2", JointType::kPrismatic, 0.2, 0.15, -0.7, 0.5, 0, 1, 0, 0},
            {"r3", JointType::kRevolute, 0.05, 0.3, 1.2, -0.3, -3, 3, 0, 0}};
  t.X_base_frame0 = IsometryFromXyzRpy({0.1, -0.2, 0.3}, {0.1, 0.2, 0.3});
  t.X_framen_tool = IsometryFromXyzRpy({0.0, 0.05, 0.1}, {-0.2, 0.1, 0.4});
  models.push_back(RobotModel::FromDh("mixed", t));
  return models;
}

Eigen::VectorXd Random(const RobotModel& m, std::mt19937_64* rng) {
  Eigen::VectorXd q(m.num_joints());
  for (int i = 0; i < m.num_joints(); ++i) {
    q[i] = std::uniform_real_distribution<double>(std::max(m.joints()[i].lower, -3.0),
                                                  std::min(m.joints()[i].upper, 3.0))(*rng);
  }
  return q;
}

TEST(JacobianTest, GeometricJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(kSeed);
  for (const RobotModel& model : Models()) {
    for (int t = 0; t < kNumConfigurations; ++t) {
      const Eigen::VectorXd q = Random(model, &rng);
      const Eigen::MatrixXd numeric =
          NumericJacobian(q, [&](const Eigen::VectorXd& x) { return model.ToolPose(x); });
      ASSERT_TRUE(testing::MatrixNear(model.GeometricJacobian(q), numeric, kJacobianTolerance))
          << model.name();
    }
  }
}

TEST(JacobianTest, OriginParameterJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(kSeed + 1);
  for (const RobotModel& model : Models()) {
    const Eigen::VectorXd p0 = model.OriginParameters();
    for (int t = 0; t < kNumConfigurations; ++t) {
      const Eigen::VectorXd q = Random(model, &rng);
      const Eigen::MatrixXd numeric = NumericJacobian(p0, [&](const Eigen::VectorXd& p) {
        RobotModel m = model;
        m.SetOriginParameters(p);
        return m.ToolPose(q);
      });
      ASSERT_TRUE(
          testing::MatrixNear(model.OriginParameterJacobian(q), numeric, kJacobianTolerance))
          << model.name();
    }
  }
}

TEST(JacobianTest, DhParameterJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(kSeed + 2);
  for (const RobotModel& model : Models()) {
    if (!model.dh()) continue;
    const Eigen::VectorXd p0 = model.DhParameters();
    for (int t = 0; t < kNumConfigurations; ++t) {
      const Eigen::VectorXd q = Random(model, &rng);
      const Eigen::MatrixXd numeric = NumericJacobian(p0, [&](const Eigen::VectorXd& p) {
        RobotModel m = model;
        m.SetDhParameters(p);
        return m.ToolPose(q);
      });
      ASSERT_TRUE(testing::MatrixNear(model.DhParameterJacobian(q), numeric, kJacobianTolerance))
          << model.name();
    }
  }
}

// A chain with a constant transform after each joint's motion (a bent link): X_base_tool by
// direct composition, independent of RobotModel's frame code.
Eigen::Isometry3d DeflectedToolPose(const RobotModel& model, const Eigen::VectorXd& q,
                                    const std::vector<Eigen::Isometry3d>& X_deflection) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < model.num_joints(); ++i) {
    const Joint& j = model.joints()[i];
    X = X * j.Origin();
    if (j.type == JointType::kPrismatic) {
      X.translate((q[i] + j.offset) * j.axis);
    } else {
      X.rotate(Eigen::AngleAxisd(q[i] + j.offset, j.axis));
    }
    X = X * X_deflection[i];
  }
  return X * model.X_last_tool();
}

// Deflections of a few mrad about random axes through points up to 0.3 m off the joint frame.
std::vector<Eigen::Isometry3d> RandomDeflections(int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> X(n);
  for (auto& D : X) {
    const Eigen::Vector3d h(0.3 * u(*rng), 0.3 * u(*rng), 0.3 * u(*rng));
    const Eigen::Vector3d w(0.005 * u(*rng), 0.005 * u(*rng), 0.005 * u(*rng));
    D = Eigen::Translation3d(h) * Eigen::AngleAxisd(w.norm(), w.normalized()) *
        Eigen::Translation3d(-h);
  }
  return X;
}

TEST(JacobianTest, DeflectedChainParameterJacobiansMatchFiniteDifferences) {
  std::mt19937_64 rng(kSeed + 3);
  for (const RobotModel& model : Models()) {
    for (int t = 0; t < kNumConfigurations / 5; ++t) {
      const Eigen::VectorXd q = Random(model, &rng);
      const std::vector<Eigen::Isometry3d> D = RandomDeflections(model.num_joints(), &rng);
      const Eigen::MatrixXd origin_numeric =
          NumericJacobian(model.OriginParameters(), [&](const Eigen::VectorXd& p) {
            RobotModel m = model;
            m.SetOriginParameters(p);
            return DeflectedToolPose(m, q, D);
          });
      ASSERT_TRUE(testing::MatrixNear(model.OriginParameterJacobian(q, D), origin_numeric,
                                      kJacobianTolerance))
          << model.name();
      // The rigid chain's Jacobian is not the deflected one's (the test can fail).
      EXPECT_FALSE(testing::MatrixNear(model.OriginParameterJacobian(q), origin_numeric,
                                       kJacobianTolerance))
          << model.name();
      if (!model.dh()) continue;
      const Eigen::MatrixXd dh_numeric =
          NumericJacobian(model.DhParameters(), [&](const Eigen::VectorXd& p) {
            RobotModel m = model;
            m.SetDhParameters(p);
            return DeflectedToolPose(m, q, D);
          });
      ASSERT_TRUE(
          testing::MatrixNear(model.DhParameterJacobian(q, D), dh_numeric, kJacobianTolerance))
          << model.name();
    }
  }
}

TEST(JacobianTest, IdentityDeflectionsGiveTheRigidJacobiansBitForBit) {
  std::mt19937_64 rng(kSeed + 4);
  for (const RobotModel& model : Models()) {
    const Eigen::VectorXd q = Random(model, &rng);
    const std::vector<Eigen::Isometry3d> I(model.num_joints(), Eigen::Isometry3d::Identity());
    EXPECT_EQ(model.OriginParameterJacobian(q, I), model.OriginParameterJacobian(q));
    if (model.dh()) {
      EXPECT_EQ(model.DhParameterJacobian(q, I), model.DhParameterJacobian(q));
    }
  }
}

TEST(JacobianTest, DhParameterNamesFollowTheTable) {
  const RobotModel model = LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<std::string> expected = {"j1.d", "j1.a", "j1.alpha", "j1.theta",
                                             "j2.d", "j2.a", "j2.alpha", "j2.theta"};
  EXPECT_EQ(model.DhParameterNames(), expected);
  EXPECT_EQ(model.OriginParameterNames().size(), 7u * 2 + 6);
  const RobotModel urdf = LoadRobot(testing::DataPath("urdf/planar2r.urdf"));
  EXPECT_THROW(urdf.DhParameterJacobian(Eigen::Vector2d::Zero()), std::logic_error);
}

}  // namespace
}  // namespace twincal::kinematics
