// SPDX-License-Identifier: MIT
// Every part of TwinOptions validates itself (IsValid: "field: expected ..., got ...", the
// field relative to the part), TwinOptions prefixes the part's path, and each part is checked
// where it enters: the twin, the multibody builder, the safety checker, the geometry and
// encoder-offset draws.
#include <gmock/gmock.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "twin_test_util.h"
#include "twincal/twin/collision_shapes.h"
#include "twincal/twin/multibody_builder.h"
#include "twincal/twin/perturbation.h"
#include "twincal/twin/safety_checker.h"

namespace twincal::twin {
namespace {

using testing::LoadArm;
using twincal::testing::ThrownMessage;
using twincal::testing::Why;

TEST(TwinOptionsTest, DefaultsAreValid) {
  EXPECT_EQ(Why(GeometricPerturbation{}), "");
  EXPECT_EQ(Why(EncoderOffsets{}), "");
  EXPECT_EQ(Why(Payload{}), "");
  EXPECT_EQ(Why(SensorOptions{}), "");
  EXPECT_EQ(Why(KeepOutBox{"box", Eigen::Isometry3d::Identity(), Eigen::Vector3d::Ones()}), "");
  EXPECT_EQ(Why(EnvironmentOptions{}), "");
  EXPECT_EQ(Why(SimulationOptions{}), "");
  EXPECT_EQ(Why(TwinOptions{}), "");
  LinkBending bending;
  bending.link = "*";
  bending.stiffness = 1e4;
  EXPECT_EQ(Why(bending), "");
  JointBacklash backlash;
  backlash.joint = "j1";
  EXPECT_EQ(Why(backlash), "");
}

TEST(TwinOptionsTest, EachPartNamesItsFieldAndValue) {
  GeometricPerturbation g;
  g.bounds = Eigen::Vector2d(0.1, -0.2);
  EXPECT_EQ(Why(g), "bounds: expected finite values >= 0, got -0.2");
  g.bounds = Eigen::Vector2d(0.1, 0.2);
  g.scale = -1;
  EXPECT_EQ(Why(g), "scale: expected a finite factor >= 0, got -1");
  EncoderOffsets e;
  e.bound = -1;
  EXPECT_EQ(Why(e), "bound: expected a finite value >= 0 (rad), got -1");
  LinkBending b;
  b.link = "link2";
  EXPECT_EQ(Why(b), "youngs_modulus: expected a value > 0 (Pa) when stiffness is not given, got 0");
  JointBacklash j;
  j.joint = "j1";
  j.width = 0.5;
  EXPECT_EQ(Why(j), "width: expected a value in [0, 0.5) rad, got 0.5");
  Payload p;
  p.mass = NAN;
  EXPECT_EQ(Why(p), "mass: expected a finite value >= 0 (kg), got nan");
  SensorOptions s;
  s.sigma_rotation = -1e-3;
  EXPECT_EQ(Why(s), "sigma_rotation: expected a finite value >= 0 (rad), got -0.001");
  s = {};
  s.X_tool_marker.translation().x() = 2e4;
  EXPECT_EQ(Why(s), "X_tool_marker: expected a finite pose within 1e4 m, got nan");
  KeepOutBox k{"box", Eigen::Isometry3d::Identity(), Eigen::Vector3d(1, 0, 1)};
  EXPECT_EQ(Why(k), "size: expected three values > 0 (m), got 0");
  EnvironmentOptions env;
  env.keep_out = {KeepOutBox{"a", Eigen::Isometry3d::Identity(), Eigen::Vector3d::Ones()}, k};
  EXPECT_EQ(Why(env), "keep_out[1].size: expected three values > 0 (m), got 0");
  SimulationOptions sim;
  sim.max_steps = 4;  // below settle_steps = 5
  EXPECT_EQ(Why(sim), "max_steps: expected an integer in [settle_steps, 1000000], got 4");
}

TEST(TwinOptionsTest, TwinOptionsPrefixThePartsPath) {
  TwinOptions o;
  o.simulation.dt = 0;
  EXPECT_EQ(Why(o), "simulation.dt: expected a value in (0, 0.1] s, got 0");
  o = {};
  o.backlash.resize(2);
  o.backlash[0].joint = "j1";
  o.backlash[1].joint = "j2";
  o.backlash[1].damping = -1;
  EXPECT_EQ(Why(o), "backlash[1].damping: expected a finite value >= 0 (N m s/rad), got -1");
  o = {};
  o.environment.ground_height = INFINITY;
  EXPECT_EQ(Why(o), "environment.ground.height: expected a finite value (m), got inf");
  o = {};
  o.environment.keep_out = {
      KeepOutBox{"a", Eigen::Isometry3d::Identity(), -Eigen::Vector3d::Ones()}};
  EXPECT_EQ(Why(o), "environment.keep_out[0].size: expected three values > 0 (m), got -1");
}

TEST(TwinOptionsTest, CheckedWhereTheyEnter) {
  const kinematics::RobotModel arm = LoadArm("planar2r");
  const int n = arm.num_joints();
  TwinOptions o;
  o.payload.mass = -2;
  EXPECT_EQ(ThrownMessage([&] { Twin twin(arm, o, 1); }),
            "payload.mass: expected a finite value >= 0 (kg), got -2");

  BodyShapes shapes(arm);
  BuildSpec spec;
  spec.bending_stiffness.assign(n + 1, 0.0);
  spec.backlash.assign(n, JointBacklash{});
  for (int j = 0; j < n; ++j) spec.backlash[j].joint = arm.joints()[j].name;
  spec.body_shapes = shapes.per_body();
  spec.simulation.solver_iterations = 0;
  EXPECT_EQ(ThrownMessage([&] { SimulatedArm built(arm, spec); }),
            "SimulatedArm: simulation.solver_iterations: expected an integer in [1, 10000], got 0");
  spec.simulation = {};
  spec.backlash[1].rotor_inertia = 0;
  EXPECT_EQ(ThrownMessage([&] { SimulatedArm built(arm, spec); }),
            "SimulatedArm: backlash[1].rotor_inertia: expected a value > 0 (kg m^2), got 0");
  spec.backlash[1].rotor_inertia = 0.05;
  EXPECT_EQ(ThrownMessage([&] { SimulatedArm built(arm, spec); }), "");

  EnvironmentOptions env;
  env.ground_height = NAN;
  EXPECT_EQ(ThrownMessage([&] { SafetyChecker checker(arm, shapes.per_body(), env); }),
            "SafetyChecker: environment.ground.height: expected a finite value (m), got nan");

  std::mt19937_64 rng(3);
  GeometricPerturbation g;
  g.parameters = GeometricPerturbation::Parameters::kOrigin;
  g.delta = Eigen::VectorXd::Constant(7 * n + 6, NAN);
  EXPECT_EQ(ThrownMessage([&] { PerturbGeometry(arm, g, &rng); }),
            "geometric.delta: expected finite values, got nan");
  EncoderOffsets e;
  e.bound = INFINITY;
  EXPECT_EQ(ThrownMessage([&] { ResolveEncoderOffsets(n, e, &rng); }),
            "encoder_offsets.bound: expected a finite value >= 0 (rad), got inf");
}

}  // namespace
}  // namespace twincal::twin
