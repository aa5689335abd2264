// SPDX-License-Identifier: MIT
// twincal.Twin: the Bullet twin of a robot (as `twincal measure --robot --twin`), and
// twincal.SimulatedArm: a scenario's simulated arm set up exactly as `twincal run` sets it up
// (simulator, distortions, sensor, seeds; the hold-out set measured first), the stand-in for
// a real arm and tracker: the same measurements as `twincal measure --scenario`.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "bindings.h"
#include "numpy_io.h"
#include "run_options.h"
#include "scenario.h"
#include "sim_source.h"
#include "test_set.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::python {
namespace {

namespace py = pybind11;

struct PyTwin {
  std::unique_ptr<kinematics::RobotModel> robot;  // the twin keeps a reference
  std::unique_ptr<twin::Twin> twin;
};

struct PySimulatedArm {
  app::Scenario scenario;
  std::unique_ptr<kinematics::RobotModel> nominal;
  std::unique_ptr<app::SimulatedSource> source;
};

py::dict MeasurementDict(const calib::Measurement& m) {
  py::dict d;
  d["q"] = m.q;
  d["pose"] = Matrix(m.X_meas_tool);
  d["position"] = Eigen::Vector3d(m.X_meas_tool.translation());
  d["rotation"] = Eigen::Matrix3d(m.X_meas_tool.linear());
  d["position_only"] = m.position_only;
  d["sigma_position"] = m.sigma_position;
  d["sigma_rotation"] = m.sigma_rotation;
  return d;
}

}  // namespace

void BindTwin(py::module_& m) {
  py::class_<PyTwin>(m, "Twin",
                     "The Bullet digital twin of a robot (docs/twin_options.md): distortions, "
                     "sensor, environment, seeded noise.")
      .def(py::init([](const std::string& robot, const std::string& options, std::uint64_t seed,
                       const std::vector<std::string>& package_path) {
             auto t = std::make_unique<PyTwin>();
             kinematics::LoadOptions lo;
             lo.package_path = package_path;
             lo.require_meshes = true;
             t->robot = std::make_unique<kinematics::RobotModel>(kinematics::LoadRobot(robot, lo));
             const twin::TwinOptions o =
                 options.empty() ? twin::TwinOptions{} : twin::LoadTwinOptionsFile(options);
             t->twin = std::make_unique<twin::Twin>(*t->robot, o, seed);
             return t;
           }),
           py::arg("robot"), py::arg("options") = "", py::arg("seed") = 1,
           py::arg("package_path") = std::vector<std::string>{},
           "The twin of the robot file `robot` (URDF or DH YAML, its meshes resolved) with the "
           "twin options YAML file `options` (\"\": none) and the seed of its distortions and "
           "noise, as `twincal measure --robot R --twin O --seed S`.")
      .def_property_readonly("robot", [](const PyTwin& t) { return *t.robot; })
      .def(
          "measure",
          [](PyTwin& t, const Eigen::VectorXd& q) {
            const twin::Measurement r = t.twin->Measure(JointVector(q, *t.robot));
            py::dict d;
            d["q"] = r.q_cmd;
            d["measured"] = Matrix(r.X_meas_marker_measured);
            d["position_only"] = r.position_only;
            d["truth"] = Matrix(r.X_base_tool_truth);
            d["meas_truth"] = Matrix(r.X_meas_marker_truth);
            d["tracker_truth"] = d["meas_truth"];  // its earlier name, still given
            d["settle_steps"] = r.settle_steps;
            return d;
          },
          py::arg("q"),
          "Moves the twin to q and measures: a dict with measured (4 x 4, measurement frame, "
          "noisy), position_only, truth (noise-free settled X_base_tool), meas_truth (noise-free "
          "X_meas_marker; also under its earlier name tracker_truth), settle_steps.");

  py::class_<PySimulatedArm>(m, "SimulatedArm",
                             "A scenario's simulated arm and sensor, set up as `twincal run` "
                             "sets it up: a stand-in for a real arm and tracker.")
      .def(py::init([](const std::string& scenario, std::uint64_t seed) {
             auto a = std::make_unique<PySimulatedArm>();
             a->scenario = app::LoadScenario(scenario);
             app::RunOverrides o;
             o.seed = seed;
             app::ApplyOverrides(o, &a->scenario);
             a->nominal = std::make_unique<kinematics::RobotModel>(
                 kinematics::LoadRobot(a->scenario.robot_file, a->scenario.load));
             a->source = app::MakeSource(a->scenario, *a->nominal);
             if (!a->scenario.external) app::BuildHoldOutSet(a->scenario, *a->nominal, *a->source);
             return a;
           }),
           py::arg("scenario"), py::arg("seed") = 0,
           "Sets up the arm of the scenario file (seed 0: the scenario's own seed).")
      .def_property_readonly(
          "robot", [](const PySimulatedArm& a) { return *a.nominal; },
          "The nominal robot (a copy).")
      .def_property_readonly("seed", [](const PySimulatedArm& a) { return a.scenario.seed; })
      .def(
          "measure",
          [](PySimulatedArm& a, const Eigen::VectorXd& q) {
            return MeasurementDict(a.source->Measure(JointVector(q, *a.nominal)));
          },
          py::arg("q"),
          "Moves the arm to q and measures: a dict with q, pose (4 x 4, measurement frame), "
          "position (3), rotation (3 x 3), position_only, sigma_position, sigma_rotation.")
      .def(
          "is_safe",
          [](const PySimulatedArm& a, const Eigen::VectorXd& q) {
            std::string why;
            const bool safe = a.source->IsSafe(JointVector(q, *a.nominal), &why);
            return py::make_tuple(safe, why);
          },
          py::arg("q"), "(True, \"\") when the arm may move to q, else (False, why).")
      .def(
          "true_pose",
          [](PySimulatedArm& a, const Eigen::VectorXd& q) {
            return Matrix(a.source->TruePose(JointVector(q, *a.nominal)));
          },
          py::arg("q"), "The noise-free measured pose at q (4 x 4), for scoring only.");
}

}  // namespace twincal::python
