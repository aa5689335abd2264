// SPDX-License-Identifier: MIT
// Physical terms of the parametric calibration model: what gravity does to an arm that is not
// rigid. Units SI; frames: "base" is the robot base frame (gravity given in it), body i is
// the frame of joint i (RobotModel), "tool" the model's tool frame.
//
// Loads. At a commanded q, on the nominal rigid chain with its nominal inertials plus a point
// payload (mass m_p at p_tool_payload, tool frame), precomputed per configuration:
//   tau_i(q)   gravity torque about joint i of every body beyond it (N m; N for prismatic),
//   M_ia(q)    gravity moment about bending axis e_a (a = 1, 2) at the hinge of link i of
//              everything beyond the hinge (N m).
// Both are affine in the payload vector pi = [m_p (kg); m_p p_tool_payload (kg m)]:
//   tau = tau_0 + A_tau pi,   M = M_0 + A_M pi.
//
// Link i's beam runs from body i's origin to the next joint's origin (or the tool); a beam
// shorter than 1 mm does not bend. Its hinge sits one third along it: a cantilever under a
// tip load with a rotational spring there matches the Euler-Bernoulli tip deflection and slope
// (the pseudo-rigid-body model). The bending axes are e1 = u.unitOrthogonal() and e2 = u x e1
// for the beam direction u (body frame). Beyond the hinge: two thirds of the link's own mass
// (centre 2/3 along the beam, same offset off it), every later body and the payload.
//
// Model. With physical parameters phi = [c_joint (n, rad/(N m)); c_bend (2n: per link
// [c_1, c_2], rad/(N m)); pi (4); beta (n, rad: half the backlash width b/2)]:
//   q_eff_i = q_i + c_joint_i tau_i + beta_i s_i
//   X_base_tool = prod_i [ X_{i-1}_Ji M_i(q_eff_i + offset_i) D_i ] X_n_tool,
//   D_i = Tr(h_i) Rot(e1, c_i1 M_i1) Rot(e2, c_i2 M_i2) Tr(-h_i)
// where s_i is the side of the free play: tanh(tau_i / s) for a joint that carries gravity
// (s = kBacklashTorqueScale, scaled down with the tilt for an axis near the vertical), and for a
// joint whose axis is parallel to gravity (no static load) the side its last move left it on: -1
// after the command increased (and for a pose with no history: approached from below), +1 after it
// decreased, unchanged when it repeated. This is the backlash behaviour of the twin
// (docs/twin_options.md). For selection (PoseLoads::tau_sd), where the torque's sign is uncertain
// the side is its expectation instead: 2 Phi(tau / sd) - 1 for tau ~ N(tau, sd^2), whose derivative
// 2 phi(tau / sd) / sd spreads over the torques that uncertainty spans rather than over s.
//
// Jacobian. d X_base_tool / d phi is exact for this model (loads are constants of q except
// through pi): columns are twists of the joints and of the two hinge axes of each link on the
// deflected chain, rows [tool-origin position (m); rotation vector (rad)], base frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Below this (N m) the smooth sign of a gravity torque rounds off; the twin switches sides
/// sharply, so only poses within this torque of a sign change disagree.
inline constexpr double kBacklashTorqueScale = 1e-2;
/// An axis closer than this to the vertical (rad, angle to gravity) carries torques that scale
/// with its tilt: its rounding band is kBacklashTorqueScale times tilt / kSideScaleTiltRad, so
/// that an axis 2 mrad off the vertical (torques of 0.01 to 0.04 N m on the WAM) is rounded
/// by 1e-3 N m, not 1e-2.
inline constexpr double kSideScaleTiltRad = 2e-2;

/// Which physical terms a calibration estimates (each off by default).
struct PhysicalTerms {
  bool joint_compliance = false;  ///< c_joint: deflection about each joint axis
  bool link_bending = false;      ///< c_bend: two bending axes per link
  bool payload = false;           ///< pi: payload mass and first moment
  bool backlash = false;          ///< beta: half the free play of each revolute joint
  bool any() const { return joint_compliance || link_bending || payload || backlash; }
};

/// Layout of the physical parameter vector phi for n joints (size 4 n + 4).
struct PhysicalLayout {
  int n = 0;
  int size() const { return 4 * n + 4; }
  int joint_compliance(int i) const { return i; }
  int bending(int i, int axis) const { return n + 2 * i + axis; }  ///< axis 0 or 1
  int payload(int k) const { return 3 * n + k; }                   ///< k = 0 mass, 1..3 moment
  int backlash(int i) const { return 3 * n + 4 + i; }
};

/// Names "compliance.J", "bending.L.e1", "bending.L.e2", "payload.mass", "payload.mx", ...,
/// "backlash.J" (J joint names, L body names), in the layout order.
std::vector<std::string> PhysicalParameterNames(const kinematics::RobotModel& model);

/// Which entries of phi exist for `model` and `terms`: bending only for links with a beam,
/// backlash only for revolute joints.
std::vector<bool> PhysicalParameterMask(const kinematics::RobotModel& model,
                                        const PhysicalTerms& terms);

/// Loads of one configuration (see the file comment), computed on the nominal model.
struct PoseLoads {
  Eigen::VectorXd tau0;        ///< n, N m
  Eigen::MatrixXd A_tau;       ///< n x 4
  Eigen::MatrixXd M0;          ///< n x 2, N m (zero for links without a beam)
  Eigen::MatrixXd A_M;         ///< 2n x 4, row 2 i + a
  Eigen::VectorXd play_side;   ///< n: the last-move side (+-1) of joints with no static load
  std::vector<bool> unloaded;  ///< n: axis parallel to gravity
  /// n: the rounding band of each loaded joint's side (N m): kBacklashTorqueScale, less for an
  /// axis within kSideScaleTiltRad of the vertical. Empty: kBacklashTorqueScale for all.
  Eigen::VectorXd side_scale;
  /// Empty, or n standard deviations of tau (N m, TorqueStddev): PhysicalToolPose then takes
  /// the side of a loaded joint whose sd exceeds its band (side_scale) as its expectation
  /// E[sign tau] = erf(tau / (sqrt(2) sd)) for tau ~ N(tau, sd^2) (see the file comment).
  Eigen::VectorXd tau_sd;
};

/// sqrt(diag(A_tau Sigma_pi A_tau^T)) (n, N m): the spread of the gravity torques that the
/// payload's uncertainty (covariance Sigma_pi of pi, 4 x 4, kg and kg m) leaves.
Eigen::VectorXd TorqueStddev(const PoseLoads& loads, const Eigen::Matrix4d& payload_covariance);

/// Beam geometry of the nominal model, shared by every configuration.
struct BeamGeometry {
  std::vector<bool> bends;              ///< per link (n), beam >= 1 mm, revolute joint
  std::vector<Eigen::Vector3d> hinge;   ///< body frame, m
  std::vector<Eigen::Vector3d> e1, e2;  ///< body frame, unit
  static BeamGeometry Of(const kinematics::RobotModel& nominal);
};

/// Loads at commanded q with gravity_base (m/s^2). play_side from the previous command
/// q_previous: -1 where the command increased or repeated, +1 where it decreased (nullptr:
/// approached from below, every side -1). A repeated command keeps the twin's side; the
/// model takes -1 there, which only matters for a joint held still across measurements.
/// The torques and moments come from `load_model` (the nominal, or the geometry of an earlier
/// estimate: link lengths and encoder offsets move the centres of mass), `beams` should be
/// BeamGeometry::Of(load_model); which joints carry no static load (axis parallel to gravity,
/// a property of the design that a fitted tilt of a few urad must not change) is judged on
/// `axis_model` (nullptr: load_model).
PoseLoads ComputeLoads(const kinematics::RobotModel& load_model, const BeamGeometry& beams,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Vector3d& gravity_base,
                       const Eigen::VectorXd* q_previous = nullptr,
                       const kinematics::RobotModel* axis_model = nullptr);

/// The command a pose of a measurement sequence was reached from: the previous pose, or for
/// the first one (k = 0) q = 0, the home pose a twin or a controller starts in (*home).
const Eigen::VectorXd* PreviousCommand(const std::vector<Eigen::VectorXd>& q, size_t k,
                                       const Eigen::VectorXd& home);

/// Loads of a measurement sequence in its order (the order the arm visited the poses); the
/// first pose is taken as reached from q = 0, the home pose a twin or a controller starts in.
std::vector<PoseLoads> ComputeSequenceLoads(const kinematics::RobotModel& load_model,
                                            const std::vector<Eigen::VectorXd>& q,
                                            const Eigen::Vector3d& gravity_base,
                                            const kinematics::RobotModel* axis_model = nullptr);

/// X_base_tool of `geometry` (calibrated geometry, offsets included) at commanded q with the
/// physical parameters phi (size 4 n + 4). With J_phi set, fills d X_base_tool / d phi
/// (6 x (4 n + 4), rows and frame as in the file comment). *q_eff (n), if given, receives the
/// effective joint values q + c_joint tau + beta s. *X_deflection (n), if given, receives the
/// link deflections D_i (identity for a link that does not bend): with q_eff and the loads
/// held, the chain's geometric-parameter Jacobian is RobotModel::DhParameterJacobian or
/// OriginParameterJacobian at (q_eff, X_deflection).
Eigen::Isometry3d PhysicalToolPose(const kinematics::RobotModel& geometry,
                                   const BeamGeometry& beams, const PoseLoads& loads,
                                   const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& phi,
                                   Eigen::MatrixXd* J_phi = nullptr,
                                   Eigen::VectorXd* q_eff = nullptr,
                                   std::vector<Eigen::Isometry3d>* X_deflection = nullptr);

}  // namespace twincal::calib
