// SPDX-License-Identifier: MIT
// twincal.Robot: a kinematics::RobotModel with NumPy in and out.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "numpy_io.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::python {

namespace py = pybind11;
using kinematics::RobotModel;

void BindRobot(py::module_& m) {
  py::class_<RobotModel>(m, "Robot",
                         "A serial chain from a URDF or DH YAML file (docs/robot_formats.md). "
                         "Joint values in rad (m for prismatic joints), lengths in m.")
      .def_static(
          "load",
          [](const std::string& path, const std::string& base, const std::string& tool,
             const std::vector<std::string>& package_path) {
            kinematics::LoadOptions o;
            o.base_link = base;
            o.tool_link = tool;
            o.package_path = package_path;
            return kinematics::LoadRobot(path, o);
          },
          py::arg("path"), py::arg("base") = "", py::arg("tool") = "",
          py::arg("package_path") = std::vector<std::string>{},
          "Loads a URDF (.urdf) or DH YAML (.yaml) robot; raises twincal.ModelError naming the "
          "file, line and element on bad input.")
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("num_joints", &RobotModel::num_joints)
      .def_property_readonly("base_link", &RobotModel::base_link)
      .def_property_readonly("tool_link", &RobotModel::tool_link)
      .def_property_readonly("joint_names",
                             [](const RobotModel& r) {
                               std::vector<std::string> names;
                               for (const auto& j : r.joints()) names.push_back(j.name);
                               return names;
                             })
      .def_property_readonly("lower_limits", &RobotModel::LowerLimits)
      .def_property_readonly("upper_limits", &RobotModel::UpperLimits)
      .def(
          "check_limits",
          [](const RobotModel& r, const Eigen::VectorXd& q) {
            return r.CheckLimits(JointVector(q, r));
          },
          py::arg("q"), "\"\" when q is inside the joint limits, else which joint is not.")
      .def(
          "fk",
          [](const RobotModel& r, const Eigen::VectorXd& q) {
            return Matrix(r.ToolPose(JointVector(q, r)));
          },
          py::arg("q"), "Nominal tool pose X_base_tool(q) as a 4 x 4 homogeneous matrix.")
      .def(
          "jacobian",
          [](const RobotModel& r, const Eigen::VectorXd& q) {
            return Eigen::MatrixXd(r.GeometricJacobian(JointVector(q, r)));
          },
          py::arg("q"),
          "Geometric Jacobian (6 x n, base frame): [v; w] = J dq, v the tool-point velocity, w "
          "the angular velocity.")
      .def_property_readonly("origin_parameter_names", &RobotModel::OriginParameterNames)
      .def_property_readonly("origin_parameters", &RobotModel::OriginParameters)
      .def(
          "origin_parameter_jacobian",
          [](const RobotModel& r, const Eigen::VectorXd& q) {
            return r.OriginParameterJacobian(JointVector(q, r));
          },
          py::arg("q"),
          "d pose error / d origin parameters (6 x (7 n + 6)), in origin_parameter_names order.")
      .def_property_readonly("has_dh", [](const RobotModel& r) { return r.dh().has_value(); })
      .def_property_readonly("dh_parameter_names",
                             [](const RobotModel& r) {
                               if (!r.dh()) throw std::invalid_argument(r.name() + ": no DH table");
                               return r.DhParameterNames();
                             })
      .def(
          "dh_parameter_jacobian",
          [](const RobotModel& r, const Eigen::VectorXd& q) {
            if (!r.dh()) throw std::invalid_argument(r.name() + ": no DH table");
            return r.DhParameterJacobian(JointVector(q, r));
          },
          py::arg("q"), "d pose error / d DH parameters [d a alpha theta_offset] per joint.")
      .def("to_urdf", &kinematics::ExportUrdf, "The model as URDF text.")
      .def("__repr__", [](const RobotModel& r) {
        return "<twincal.Robot '" + r.name() + "', " + std::to_string(r.num_joints()) + " joints>";
      });
}

}  // namespace twincal::python
