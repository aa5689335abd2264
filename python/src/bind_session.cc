// SPDX-License-Identifier: MIT
// twincal.Session: an ask/tell session directory (`twincal session start / ask / tell`,
// docs/live.md) driven from Python. Every tell is journaled before the model sees it; a
// session left by a killed process is continued by Session.open(dir).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>

#include "bindings.h"
#include "live_session.h"
#include "numpy_io.h"

namespace twincal::python {
namespace {

namespace py = pybind11;
using app::LiveSession;

double Sigma(double given, double scenario_default, const char* name) {
  if (!std::isfinite(given) || given < 0)
    throw std::invalid_argument(std::string(name) +
                                ": expected a finite value >= 0 (0: the "
                                "scenario's sensor noise)");
  return given > 0 ? given : scenario_default;
}

// The measurement Tell takes, checked as `twincal tell` checks a line.
calib::Measurement ToMeasurement(const LiveSession& live, const Eigen::VectorXd& q,
                                 const Eigen::Matrix4d& pose, double sigma_position,
                                 double sigma_rotation) {
  const twin::SensorOptions& sensor = live.scenario().twin.sensor;
  calib::Measurement m;
  m.q = JointVector(q, live.nominal());
  if (!(pose.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).isZero(0))
    throw std::invalid_argument("pose: the last row of a 4 x 4 pose must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = sensor.position_only() ? Eigen::Matrix3d::Identity()
                                                 : Eigen::Matrix3d(pose.topLeftCorner<3, 3>());
  m.X_meas_tool = Isometry(pose.topRightCorner<3, 1>(), R, "pose");
  m.position_only = sensor.position_only();
  m.sigma_position = Sigma(sigma_position, sensor.sigma_position, "sigma_position");
  m.sigma_rotation =
      sensor.position_only() ? 0 : Sigma(sigma_rotation, sensor.sigma_rotation, "sigma_rotation");
  return m;
}

py::dict MetricsDict(const calib::Metrics& c) {
  py::dict d;
  d["num_measurements"] = c.num_measurements;
  d["position_rms"] = c.position_rms;
  d["position_max"] = c.position_max;
  d["rotation_rms"] = c.rotation_rms;
  d["paper_norm"] = c.paper_norm;
  return d;
}

// The session and, once its budget is reached and its results written, the run as it stood
// before LiveSession::WriteResults finished it (Finish hands the run over to the files).
struct PySession {
  std::unique_ptr<LiveSession> live;
  std::optional<calib::RunResult> finished;
  const calib::RunResult& result() const { return finished ? *finished : live->session().result(); }
};

py::list Poses(const std::vector<calib::PendingPose>& poses) {
  py::list out;
  for (const calib::PendingPose& p : poses) out.append(p.q);
  return out;
}

}  // namespace

void BindSession(py::module_& m) {
  py::class_<PySession>(m, "Session",
                        "An ask/tell calibration session in a directory (docs/live.md).")
      .def_static(
          "start",
          [](const std::string& scenario, const std::string& out, std::uint64_t seed, int budget,
             const std::string& strategy, const std::string& check_csv) {
            app::RunOverrides o;
            o.seed = seed;
            o.budget = budget;
            o.strategy = strategy;
            return PySession{LiveSession::Start(scenario, out, o, check_csv), std::nullopt};
          },
          py::arg("scenario"), py::arg("out"), py::arg("seed") = 0, py::arg("budget") = 0,
          py::arg("strategy") = "", py::arg("check_csv") = "",
          "Starts a session of the scenario in the new directory `out` (as `twincal session "
          "start`); 0 or \"\" keep the scenario's seed, budget and strategy.")
      .def_static(
          "open",
          [](const std::string& dir) {
            return PySession{LiveSession::Open(dir), std::nullopt};
          },
          py::arg("dir"), "Opens the session in `dir` (replays its journal).")
      .def(
          "ask",
          [](PySession& s, int count) {
            if (s.finished) return py::list();
            return Poses(s.live->Ask(count));
          },
          py::arg("count") = 0,
          "The next poses to measure (a list of joint vectors), journaled as pending; asks "
          "again for the open round's poses while it is not fully told; [] when done.")
      .def(
          "tell",
          [](PySession& s, const Eigen::VectorXd& q, const Eigen::Matrix4d& pose,
             double sigma_position, double sigma_rotation, bool unplanned) {
            if (s.finished)
              throw std::invalid_argument("tell: the session is done (its budget is reached)");
            LiveSession& live = *s.live;
            const calib::Measurement meas =
                ToMeasurement(live, q, pose, sigma_position, sigma_rotation);
            std::string why;
            if (live.session().FirstRefused({meas}, {unplanned}, &why) >= 0)
              throw std::invalid_argument(why);
            live.Tell(meas, unplanned);
            if (live.session().done()) {
              s.finished = live.session().result();
              live.WriteResults();
            }
          },
          py::arg("q"), py::arg("pose"), py::arg("sigma_position") = 0.0,
          py::arg("sigma_rotation") = 0.0, py::arg("unplanned") = false,
          "Tells the measured pose (4 x 4, measurement frame) at q: journaled, then learnt. "
          "When the budget is reached the results files of `twincal run` are written.")
      .def(
          "fail",
          [](PySession& s, const Eigen::VectorXd& q, const std::string& why) {
            if (s.finished)
              throw std::invalid_argument("fail: the session is done (its budget is reached)");
            if (why.empty() || why.size() > 500)
              throw std::invalid_argument("fail: why: expected a non-empty message of at most "
                                          "500 characters");
            LiveSession& live = *s.live;
            if (!live.PendingAt(JointVector(q, live.nominal())))
              throw std::invalid_argument("fail: q is not a pending pose");
            live.Fail(q, why);
            if (live.session().done()) {
              s.finished = live.session().result();
              live.WriteResults();
            }
          },
          py::arg("q"), py::arg("why"),
          "Reports that the pending pose at q could not be measured (`why`: the reason): "
          "journaled, then skipped, so that the next ask picks another pose (`twincal tell` "
          "with a {\"q\": ..., \"failed\": ...} line).")
      .def_property_readonly(
          "done",
          [](const PySession& s) { return s.finished.has_value() || s.live->session().done(); })
      .def_property_readonly(
          "num_measurements",
          [](const PySession& s) { return static_cast<int>(s.result().measurements.size()); })
      .def_property_readonly("pending",
                             [](const PySession& s) {
                               return s.finished ? py::list() : Poses(s.live->session().pending());
                             })
      .def_property_readonly("dir", [](const PySession& s) { return s.live->dir(); })
      .def_property_readonly(
          "initial", [](const PySession& s) { return MetricsDict(s.result().initial); },
          "The nominal model's hold-out metrics (position_rms in m, rotation_rms in rad, ...).")
      .def_property_readonly(
          "curve",
          [](const PySession& s) {
            py::list out;
            for (const calib::Metrics& c : s.result().curve) out.append(MetricsDict(c));
            return out;
          },
          "The hold-out learning curve of the closed rounds: a dict per round (for a "
          "parametric or hybrid model, results.json's last entry is rescored after the final "
          "identification).");
}

}  // namespace twincal::python
