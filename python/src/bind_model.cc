// SPDX-License-Identifier: MIT
// twincal.CorrectedModel: a model file (docs/calibration.md, "Model file") and its
// prediction, as `twincal predict`.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "numpy_io.h"
#include "twincal/calib/corrected_model.h"

namespace twincal::python {

namespace py = pybind11;
using calib::CorrectedModel;

void BindModel(py::module_& m) {
  py::class_<CorrectedModel>(m, "CorrectedModel",
                             "A calibrated model: the parametric part plus the GP residual.")
      .def_static("load", &CorrectedModel::Load, py::arg("path"),
                  "Loads a model file written by `twincal run` or `twincal calibrate`; raises "
                  "twincal.ModelError naming the file, line and field on a bad file.")
      .def_static("load_string", &CorrectedModel::LoadString, py::arg("text"),
                  py::arg("source") = "<string>")
      .def_property_readonly("num_joints", &CorrectedModel::num_joints)
      .def_property_readonly(
          "robot", [](const CorrectedModel& c) { return c.base_model(); },
          "The parametric (or nominal) base model (a copy).")
      .def(
          "predict",
          [](const CorrectedModel& c, const Eigen::VectorXd& q) {
            const calib::CorrectedPose p = c.Predict(JointVector(q, c.base_model()));
            return py::make_tuple(Matrix(p.X_meas_tool), p.stddev);
          },
          py::arg("q"),
          "(pose, stddev): the corrected measured tool pose at q (4 x 4) and the residual's "
          "standard deviation per output (m, rad).")
      .def(
          "predict_many",
          [](const CorrectedModel& c, const Eigen::MatrixXd& Q) {
            if (Q.cols() != c.num_joints())
              throw std::invalid_argument("Q: expected M x " + std::to_string(c.num_joints()) +
                                          " joint values, got " + std::to_string(Q.rows()) + " x " +
                                          std::to_string(Q.cols()));
            for (Eigen::Index i = 0; i < Q.rows(); ++i)
              JointVector(Q.row(i).transpose(), c.base_model(), "Q[" + std::to_string(i) + "]");
            const std::vector<calib::CorrectedPose> ps = c.PredictMany(Q.transpose());
            std::vector<Eigen::Matrix4d> poses;
            Eigen::MatrixXd sd(Q.rows(), ps.empty() ? 0 : ps[0].stddev.size());
            for (size_t i = 0; i < ps.size(); ++i) {
              poses.push_back(Matrix(ps[i].X_meas_tool));
              sd.row(i) = ps[i].stddev.transpose();
            }
            return py::make_tuple(poses, sd);
          },
          py::arg("Q"),
          "Batched predict at the M rows of Q (M x n): (list of M poses, M x P stddevs).");
}

}  // namespace twincal::python
