// SPDX-License-Identifier: MIT
// A serial RobotModel as a double-precision btMultiBody in its own btMultiBodyDynamicsWorld,
// with the twin's compliant links, backlash and payload built in.
//
// Bullet link frames are centre-of-mass frames in principal axes. For a joint with frame J
// (pivot, axis a_J) between parent link P and child C, with X_P_J and X_J_C fixed at zero
// joint angle, X_P_C(q) = X_P_J Rot(a_J, q) X_J_C, which Bullet takes as
//   rotParentToThis = (R_P_J R_J_C)^T, axis = R_J_C^T a_J,
//   parentComToThisPivotOffset = p_P_J (P frame), thisPivotToThisComOffset = R_J_C^T p_J_C.
// The world frame is the robot's base link frame.
//
// Per model joint i (Bullet links in chain order):
//   - rigid: one revolute/prismatic link held at its target (motor side);
//   - backlash b: a rotor at the pivot (motor side, at the target) and the body on it about
//     the same axis, its free-play angle set to +-b/2 by the load side (Step);
//   - bending: the body is cut at a hinge one third along its beam (joint to next joint, or
//     to the tool): proximal segment, a light link on a spring about bending axis e1, the
//     distal segment on a spring about e2 (e1, e2 perpendicular to the beam). Masses are
//     split by length (1/3, 2/3) keeping the body's centre of mass.
// Step() is one quasi-static relaxation sweep: springs take k theta = tau, free play rests on
// the side of tau (tau: gravity torque about the joint axis of all links beyond it); see
// docs/twin_options.md. DynamicStep() is one Bullet step (stepSimulation(dt, 0)) from there:
// PD joint motors (btMultiBodyJointMotor) on the motor-side joints, explicit spring and
// damping torques on the bending joints (segment inertia raised for omega dt < 0.4), and each
// free-play joint held by a motor at the side the static solve chose (a limit contact at
// +-b/2 jittered on the WAM), with the rotor-link damping as a joint torque.
// The payload point mass is added to the last segment of the last body.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "twincal/kinematics/robot_model.h"
#include "twincal/twin/twin_options.h"

class btMultiBody;
class btMultiBodyDynamicsWorld;
class btCollisionShape;

namespace twincal::twin {

/// What to build, resolved per body and joint.
struct BuildSpec {
  /// Spring stiffness at the hinge of each body (size n + 1, index = body; 0: rigid), N m/rad.
  std::vector<double> bending_stiffness;
  /// Backlash of each joint (size n; width 0: none).
  std::vector<JointBacklash> backlash;
  Payload payload;
  SimulationOptions simulation;
  /// Collision shape of each body in its body frame (size n + 1; may be null). Not owned;
  /// must outlive the arm.
  std::vector<btCollisionShape*> body_shapes;
};

class SimulatedArm {
 public:
  /// Builds the arm of `model` (its joint origins are the twin's actual geometry).
  /// Throws std::invalid_argument for a spec of the wrong size, a backlash, payload or
  /// simulation part that fails its IsValid, or bending/backlash on a prismatic joint.
  SimulatedArm(const kinematics::RobotModel& model, const BuildSpec& spec);
  ~SimulatedArm();
  SimulatedArm(const SimulatedArm&) = delete;
  SimulatedArm& operator=(const SimulatedArm&) = delete;

  int num_joints() const { return static_cast<int>(motor_link_.size()); }
  int num_bullet_links() const;
  int num_springs() const { return static_cast<int>(springs_.size()); }

  /// Sets the motor targets (joint angles actually reached, rad or m, size n) and places the
  /// motor-side joints at them with zero velocity; springs and free-play joints keep their
  /// deflections (settling starts from the previous equilibrium), velocities are zeroed.
  /// Records each backlash joint's move direction (the side at zero load).
  void Command(const Eigen::VectorXd& q_joint);
  /// One quasi-static relaxation sweep of the passive joints (springs, free play) towards
  /// the static equilibrium under gravity at the current configuration.
  void Step();
  /// Prepares the dynamic settle from the current (quasi-static) state: zero velocities, the
  /// free-play motors targeted at the resting side of each joint.
  void BeginDynamic();
  /// One dynamic step of dt (stepSimulation(dt, 0)) with the spring and damping torques of
  /// the current state applied.
  void DynamicStep();
  /// X_base_tool from Bullet's link world transforms (forward kinematics of the current
  /// multibody state).
  Eigen::Isometry3d ToolPose();
  /// X_base_body for every body (size n + 1) from Bullet's link transforms.
  std::vector<Eigen::Isometry3d> BodyPoses();
  /// Free-play angle of joint i (rad, 0 without backlash): link angle minus rotor angle.
  double BacklashAngle(int joint) const;
  /// Spring angles (rad), in build order.
  Eigen::VectorXd SpringAngles() const;

 private:
  struct Spring {
    int link;
    double k, c;
  };
  struct FreeJoint {
    int link;
    double half_width;   // b / 2
    int side = -1;       // resting side, +1 or -1
    int approach = -1;   // trailing side of the last move (-1: approached from below)
    int flips = 0;       // side changes in this Measure
    double damping = 0;  // rotor-link viscous damping (N m s/rad), dynamic settle
  };
  void UpdateKinematics();

  struct World;
  std::unique_ptr<World> w_;
  btMultiBody* mb_ = nullptr;
  std::vector<int> motor_link_;  // per joint
  std::vector<int> free_link_;   // per joint, -1 without backlash
  std::vector<Spring> springs_;
  std::vector<FreeJoint> free_joints_;
  std::vector<int> body_link_;               // per body: Bullet link carrying its frame (-1 base)
  std::vector<Eigen::Isometry3d> X_C_body_;  // body frame in that link's COM frame
  int tool_link_ = -1;
  Eigen::Isometry3d X_C_tool_ = Eigen::Isometry3d::Identity();
};

}  // namespace twincal::twin
