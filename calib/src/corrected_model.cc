// SPDX-License-Identifier: MIT
#include "twincal/calib/corrected_model.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>
#include <vector>

#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/atomic_file.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_reader.h"

namespace twincal::calib {
namespace {

constexpr char kFormat[] = "twincal-corrected-model";
constexpr int kVersion = 1;
// Load's ranges (docs/calibration.md): |log-hyperparameter| (exp(+-50) stays far from
// overflow in the kernel), |joint value or position| (rad, m) and the shortest quaternion
// that is not "zero"; the row cap kMaxModelMeasurements is in the header.
constexpr double kMaxLogHyperparameter = 50.0;
constexpr double kMaxModelValue = 1e6;
constexpr double kMinQuaternionNorm = 1e-9;

std::string Num(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

template <typename Vector>
std::string List(const Vector& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + Num(v[i]);
  return out + "]";
}

void Indent(std::ostringstream& os, const std::string& text, const char* prefix) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) os << prefix << line << "\n";
}

// A YAML list of numbers, or a ModelError at its line naming `field`.
std::vector<double> NumberList(const YAML::Node& n, const std::string& path,
                               const std::string& field) {
  try {
    return n.as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    throw kinematics::ModelError(path, n.Mark().line + 1, field, "expected a list of numbers");
  }
}

}  // namespace

void SaveCorrectedModel(const Calibrator& calibrator, const std::string& path) {
  const ResidualModel& r = *calibrator.residual();
  const ResidualModelOptions& o = r.options();
  std::ostringstream os;
  os << "format: " << kFormat << "\nversion: " << kVersion
     << "\nmodel: " << ToString(calibrator.options().model) << "\noutputs: " << ToString(o.outputs)
     << "\nkernel: {type: "
     << (o.kernel == KernelType::kMatern52 ? "matern52" : "squared-exponential")
     << ", ard: " << (o.ard ? "true" : "false")
     << ", shared: " << (o.gp.shared_kernel ? "true" : "false") << "}\n";
  if (o.approximation == GpApproximation::kInducing) {  // absent: exact (files before it)
    os << "gp: {approximation: " << ToString(o.approximation)
       << ", inducing_points: " << o.inducing_points;
    if (o.inducing_selection != InducingSelection::kStrided)  // absent: strided
      os << ", inducing_selection: " << ToString(o.inducing_selection);
    os << "}\n";
  }
  os << "kernels:\n";
  for (const Kernel& k : r.kernels()) {
    os << "  - [";
    for (Eigen::Index i = 0; i < k.log_params().size(); ++i) {
      os << (i ? ", " : "") << Num(k.log_params()[i]);
    }
    os << "]\n";
  }
  os << "base_urdf: |\n";
  Indent(os, kinematics::ExportUrdf(calibrator.parametric()), "  ");
  const ParametricEstimate& e = calibrator.estimate();
  if (calibrator.options().model != ModelKind::kNonparametric && e.physics.size() > 0 &&
      !e.physics.isZero(0)) {
    os << "physics:\n  gravity: " << List(e.gravity_base) << "\n  phi: " << List(e.physics)
       << "\n  nominal_urdf: |\n";
    Indent(os, kinematics::ExportUrdf(e.nominal), "    ");
    os << "  load_urdf: |\n";  // the geometry the gravity loads are computed on
    Indent(os, kinematics::ExportUrdf(e.load_model), "    ");
  }
  if (calibrator.options().model != ModelKind::kNonparametric && e.covariance.size() > 0) {
    // The parametric estimate and its posterior covariance (informative; not read back).
    os << "parameters:\n  names: [";
    for (size_t i = 0; i < e.all_names.size(); ++i) os << (i ? ", " : "") << e.all_names[i];
    os << "]\n  values: " << List(e.all_values) << "\n  stddev: " << List(e.stddev)
       << "\n  covariance:\n";
    for (Eigen::Index i = 0; i < e.covariance.rows(); ++i) {
      os << "    - " << List(e.covariance.row(i)) << "\n";
    }
  }
  os << "measurements:\n";
  for (const Measurement& m : r.measurements()) {
    os << "  - [";
    for (Eigen::Index i = 0; i < m.q.size(); ++i) os << Num(m.q[i]) << ", ";
    const Eigen::Vector3d p = m.X_meas_tool.translation();
    const Eigen::Quaterniond q(m.X_meas_tool.linear());
    os << Num(p.x()) << ", " << Num(p.y()) << ", " << Num(p.z()) << ", " << Num(q.w()) << ", "
       << Num(q.x()) << ", " << Num(q.y()) << ", " << Num(q.z()) << ", "
       << (m.position_only ? 1 : 0) << "]\n";
  }
  kinematics::WriteFileAtomically(path, os.str());
}

CorrectedModel CorrectedModel::Load(const std::string& path) {
  return LoadString(kinematics::YamlReader::ReadFile(path), path);
}

CorrectedModel CorrectedModel::LoadString(const std::string& text, const std::string& path) {
  kinematics::YamlReader r(path);
  const YAML::Node root = r.Parse(text);
  if (!root.IsMap()) {
    r.Error(1, "", "expected a mapping at the top level, got " + r.Describe(root));
    r.ThrowIfErrors();
  }
  // Every yaml-cpp conversion error below (a list where a number belongs, "abc" for a bool)
  // becomes a ModelError naming the file and line.
  try {
    return Parse(root, path);
  } catch (const YAML::Exception& e) {
    throw kinematics::ModelError(path, e.mark.line + 1, "",
                                 "unexpected value (" + e.msg + "); see docs/calibration.md");
  }
}

namespace {

using kinematics::ModelError;

// Unknown keys of `map` (path: its own), all reported at once.
void CheckKeys(const std::string& source, const YAML::Node& map, const std::string& path,
               const std::vector<std::string>& allowed) {
  kinematics::YamlReader r(source);
  r.CheckMap(map, path, allowed);
  r.ThrowIfErrors();
}

int Line(const YAML::Node& n) { return n.IsDefined() ? n.Mark().line + 1 : 0; }

// root[key], or a ModelError when it is missing.
YAML::Node Need(const YAML::Node& root, const char* key, const std::string& path) {
  const YAML::Node n = root[key];
  if (!n) throw ModelError(path, 0, key, "missing required field");
  return n;
}

ModelKind ParseKind(const YAML::Node& root, const std::string& path) {
  const std::string kind = Need(root, "model", path).as<std::string>();
  for (ModelKind k : {ModelKind::kNonparametric, ModelKind::kHybrid, ModelKind::kParametric})
    if (kind == ToString(k)) return k;
  throw ModelError(path, Line(root["model"]), "model",
                   "expected nonparametric, hybrid or parametric, got \"" + kind + "\"");
}

// The optional gp section: {approximation: exact | inducing, inducing_points: m,
// inducing_selection: strided | pivoted-cholesky (optional)}.
void ParseGpSection(const YAML::Node& gp, const std::string& path, ResidualModelOptions* o) {
  if (!gp.IsMap()) throw ModelError(path, Line(gp), "gp", "expected a mapping");
  CheckKeys(path, gp, "gp", {"approximation", "inducing_points", "inducing_selection"});
  const YAML::Node a = gp["approximation"];
  if (!a || !a.IsScalar() || !ParseGpApproximation(a.Scalar(), &o->approximation)) {
    throw ModelError(path, Line(a ? a : gp), "gp.approximation", "expected exact or inducing");
  }
  const YAML::Node m = gp["inducing_points"], sel = gp["inducing_selection"];
  if (o->approximation == GpApproximation::kExact) {
    if (m || sel) {
      throw ModelError(path, Line(m ? m : sel), m ? "gp.inducing_points" : "gp.inducing_selection",
                       "only with approximation inducing");
    }
    return;
  }
  if (sel && (!sel.IsScalar() || !ParseInducingSelection(sel.Scalar(), &o->inducing_selection))) {
    throw ModelError(path, Line(sel), "gp.inducing_selection",
                     "expected strided or pivoted-cholesky");
  }
  int points = 0;
  if (!m || !m.IsScalar() || !YAML::convert<int>::decode(m, points) || points < 1 ||
      points > static_cast<int>(kMaxModelMeasurements)) {
    throw ModelError(path, Line(m ? m : gp), "gp.inducing_points",
                     "expected an integer from 1 to " + std::to_string(kMaxModelMeasurements));
  }
  o->inducing_points = points;
}

// outputs and kernel: the residual model's options.
ResidualModelOptions ParseResidualOptions(const YAML::Node& root, const std::string& path) {
  ResidualModelOptions o;
  const std::string outputs = Need(root, "outputs", path).as<std::string>();
  bool outputs_ok = false;
  for (ResidualOutputs r : {ResidualOutputs::kPositionRotation,
                            ResidualOutputs::kPositionQuaternion, ResidualOutputs::kPosition}) {
    if (outputs == ToString(r)) {
      o.outputs = r;
      outputs_ok = true;
    }
  }
  if (!outputs_ok) {
    throw ModelError(path, Line(root["outputs"]), "outputs",
                     "expected position-rotation, position-quaternion or position");
  }
  const YAML::Node kernel = Need(root, "kernel", path);
  if (!kernel.IsMap()) throw ModelError(path, Line(kernel), "kernel", "expected a mapping");
  CheckKeys(path, kernel, "kernel", {"type", "ard", "shared"});
  for (const char* k : {"type", "ard", "shared"}) {
    if (!kernel[k])
      throw ModelError(path, Line(kernel), std::string("kernel.") + k, "missing required field");
  }
  const std::string type = kernel["type"].as<std::string>();
  if (type != "matern52" && type != "squared-exponential") {
    throw ModelError(path, Line(kernel["type"]), "kernel.type",
                     "expected matern52 or squared-exponential, got \"" + type + "\"");
  }
  o.kernel = type == "matern52" ? KernelType::kMatern52 : KernelType::kSquaredExponential;
  o.ard = kernel["ard"].as<bool>();
  o.gp.shared_kernel = kernel["shared"].as<bool>();
  if (const YAML::Node gp = root["gp"]) ParseGpSection(gp, path, &o);
  return o;
}

// Every value finite and at most `limit` in magnitude, or a ModelError at `line` naming
// `field`, the bound and the value (`what` follows the bound, e.g. " in magnitude (rad, m)").
void CheckFiniteWithin(const std::vector<double>& values, double limit, const std::string& path,
                       int line, const std::string& field, const std::string& what) {
  for (double x : values) {
    if (!std::isfinite(x) || std::abs(x) > limit) {
      throw ModelError(
          path, line, field,
          "expected finite values of at most " + Num(limit) + what + ", got " + Num(x));
    }
  }
}

// The physics section: the estimate's prediction with the frame and marker already folded
// into `base`.
std::shared_ptr<ParametricEstimate> ParsePhysics(const YAML::Node& ph, const std::string& path,
                                                 const kinematics::RobotModel& base) {
  auto pb = std::make_shared<ParametricEstimate>();
  pb->model = base;
  if (!ph.IsMap() || !ph["nominal_urdf"] || !ph["nominal_urdf"].IsScalar()) {
    throw ModelError(path, Line(ph), "physics",
                     "expected a mapping with gravity, phi and nominal_urdf");
  }
  CheckKeys(path, ph, "physics", {"gravity", "phi", "nominal_urdf", "load_urdf"});
  pb->nominal =
      kinematics::LoadUrdfString(ph["nominal_urdf"].Scalar(), {}, path + " (physics.nominal_urdf)");
  pb->load_model = pb->nominal;
  if (const YAML::Node lu = ph["load_urdf"]) {
    if (!lu.IsScalar())
      throw ModelError(path, Line(lu), "physics.load_urdf", "expected a URDF text");
    pb->load_model = kinematics::LoadUrdfString(lu.Scalar(), {}, path + " (physics.load_urdf)");
  }
  pb->beams = BeamGeometry::Of(pb->load_model);
  const auto phi = NumberList(ph["phi"], path, "physics.phi");
  const auto g = NumberList(ph["gravity"], path, "physics.gravity");
  const int size = PhysicalLayout{base.num_joints()}.size();
  if (static_cast<int>(phi.size()) != size || g.size() != 3 ||
      pb->nominal.num_joints() != base.num_joints() ||
      pb->load_model.num_joints() != base.num_joints()) {
    throw ModelError(path, Line(ph), "physics",
                     "expected phi of " + std::to_string(size) +
                         " numbers, gravity of 3 and a nominal_urdf and load_urdf with " +
                         std::to_string(base.num_joints()) + " joints");
  }
  // Physical terms are small (compliances in rad/(N m), a payload in kg): a non-finite or
  // huge one would make every prediction non-finite.
  CheckFiniteWithin(phi, kMaxModelValue, path, Line(ph), "physics.phi", " in magnitude");
  CheckFiniteWithin(g, kMaxModelValue, path, Line(ph), "physics.gravity", " in magnitude");
  pb->physics = Eigen::Map<const Eigen::VectorXd>(phi.data(), size);
  pb->gravity_base = Eigen::Vector3d(g[0], g[1], g[2]);
  return pb;
}

// The kernels list: one list of log-hyperparameters per kernel, in place.
void ParseKernels(const YAML::Node& ks, const std::string& path, std::vector<Kernel>* kernels) {
  if (!ks.IsSequence() || ks.size() != kernels->size()) {
    throw ModelError(path, Line(ks), "kernels",
                     "expected " + std::to_string(kernels->size()) + " kernels");
  }
  for (size_t g = 0; g < kernels->size(); ++g) {
    Kernel& k = (*kernels)[g];
    const std::string field = "kernels[" + std::to_string(g) + "]";
    const auto v = NumberList(ks[g], path, field);
    if (static_cast<int>(v.size()) != k.num_params()) {
      throw ModelError(path, Line(ks[g]), field,
                       "expected " + std::to_string(k.num_params()) + " log-hyperparameters");
    }
    for (double x : v) {
      if (!std::isfinite(x) || std::abs(x) > kMaxLogHyperparameter) {
        throw ModelError(path, Line(ks[g]), field,
                         "expected log-hyperparameters in [-" + Num(kMaxLogHyperparameter) + ", " +
                             Num(kMaxLogHyperparameter) + "], got " + Num(x));
      }
    }
    k.set_log_params(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
  }
}

// The measurements list: rows of q (n), position (3), quaternion w x y z (4), position_only.
std::vector<Measurement> ParseMeasurements(const YAML::Node& rows, const std::string& path, int n) {
  if (!rows.IsSequence() || rows.size() == 0 || rows.size() > kMaxModelMeasurements) {
    throw ModelError(path, Line(rows), "measurements",
                     "expected a list of 1 to " + std::to_string(kMaxModelMeasurements) + " rows");
  }
  std::vector<Measurement> measurements;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const YAML::Node row = rows[i];
    const std::string field = "measurements[" + std::to_string(i) + "]";
    const auto v = NumberList(row, path, field);
    if (static_cast<int>(v.size()) != n + 8) {
      throw ModelError(path, Line(row), field,
                       "expected " + std::to_string(n + 8) + " numbers per row");
    }
    CheckFiniteWithin(v, kMaxModelValue, path, Line(row), field, " in magnitude (rad, m)");
    const Eigen::Quaterniond quat(v[n + 3], v[n + 4], v[n + 5], v[n + 6]);
    if (!(quat.norm() > kMinQuaternionNorm)) {
      throw ModelError(path, Line(row), field,
                       "expected a non-zero orientation quaternion (w, x, y, z)");
    }
    Measurement m;
    m.q = Eigen::Map<const Eigen::VectorXd>(v.data(), n);
    m.X_meas_tool.translation() = Eigen::Vector3d(v[n], v[n + 1], v[n + 2]);
    m.X_meas_tool.linear() = quat.normalized().toRotationMatrix();
    m.position_only = v[n + 7] != 0.0;
    measurements.push_back(std::move(m));
  }
  return measurements;
}

}  // namespace

CorrectedModel CorrectedModel::Parse(const YAML::Node& root, const std::string& path) {
  CheckKeys(path, root, "",
            {"format", "version", "model", "outputs", "kernel", "gp", "kernels", "base_urdf",
             "physics", "parameters", "measurements"});
  if (Need(root, "format", path).as<std::string>() != kFormat ||
      Need(root, "version", path).as<int>() != kVersion) {
    throw ModelError(path, Line(root["format"]), "format",
                     std::string("expected \"") + kFormat + "\" version 1");
  }
  CorrectedModel out;
  out.kind_ = ParseKind(root, path);
  const ResidualModelOptions o = ParseResidualOptions(root, path);
  const kinematics::RobotModel base = kinematics::LoadUrdfString(
      Need(root, "base_urdf", path).as<std::string>(), {}, path + " (base_urdf)");
  out.residual_ = std::make_shared<ResidualModel>(base, o);
  if (const YAML::Node ph = root["physics"]) {
    const std::shared_ptr<ParametricEstimate> pb = ParsePhysics(ph, path, base);
    out.residual_->SetBaseModel(base, [pb](const Eigen::VectorXd& q, const Eigen::VectorXd* prev) {
      return pb->PredictMeasurement(q, prev);
    });
  }
  std::vector<Kernel> kernels = out.residual_->kernels();
  ParseKernels(Need(root, "kernels", path), path, &kernels);
  out.residual_->SetKernels(std::move(kernels));  // no data yet: nothing is factorised
  // One batch factorisation at the saved hyperparameters; a parametric model needs no GP.
  out.residual_->SetMeasurements(
      ParseMeasurements(Need(root, "measurements", path), path, base.num_joints()),
      out.kind_ != ModelKind::kParametric);
  return out;
}

CorrectedPose CorrectedModel::Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  if (kind_ == ModelKind::kParametric) {
    CorrectedPose p;
    p.X_meas_tool = residual_->BasePose(q);
    p.mean = Eigen::VectorXd::Zero(residual_->num_outputs());
    p.stddev = Eigen::VectorXd::Zero(residual_->num_outputs());
    return p;
  }
  return residual_->Predict(q);
}

std::vector<CorrectedPose> CorrectedModel::PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                                       PredictWhat what) const {
  if (kind_ != ModelKind::kParametric) return residual_->PredictMany(Q, what);
  std::vector<CorrectedPose> out(Q.cols());
  const int p = residual_->num_outputs();
  for (Eigen::Index j = 0; j < Q.cols(); ++j) {
    out[j].X_meas_tool = residual_->BasePose(Q.col(j));
    out[j].mean = Eigen::VectorXd::Zero(p);
    if (what == PredictWhat::kMeanAndVariance) out[j].stddev = Eigen::VectorXd::Zero(p);
  }
  return out;
}

}  // namespace twincal::calib
