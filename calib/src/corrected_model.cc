// SPDX-License-Identifier: MIT
#include "twincal/calib/corrected_model.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <iomanip>
#include <memory>
#include <sstream>
#include <utility>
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
// overflow in the kernel) and the shortest quaternion that is not "zero"; every number's
// 1e6 bound is kModelNumbers below, the row cap kMaxModelMeasurements is in the header.
constexpr double kMaxLogHyperparameter = 50.0;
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

namespace {

using kinematics::YamlReader;

// Every number of a model file is at most 1e6 in magnitude (rad, m, kg, log-hyperparameters):
// a larger one makes predictions overflow or lose every digit.
constexpr kinematics::NumberLimits kModelNumbers{6, true};
// Rows of a bad measurement list that are reported one by one; the count of the others follows.
constexpr int kMaxReportedRows = 20;

// The top-level fields read before the model is built (the rest need the robot).
struct Header {
  ModelKind kind = ModelKind::kNonparametric;
  ResidualModelOptions options;
  std::string base_urdf;
};

template <typename Enum>
std::vector<std::pair<std::string, Enum>> NamesOf(std::initializer_list<Enum> values) {
  std::vector<std::pair<std::string, Enum>> table;
  for (Enum v : values) table.emplace_back(ToString(v), v);
  return table;
}

// The optional gp section: {approximation: exact | inducing, inducing_points: m,
// inducing_selection: strided | pivoted-cholesky (optional; absent: strided)}.
void BindGpSection(YamlReader& r, const YAML::Node& gp, const std::string& path,
                   ResidualModelOptions* o) {
  long long points = -1;
  const bool map = r.BindFields(
      gp, path,
      {kinematics::Required(
           kinematics::EnumField("approximation",
                                 NamesOf({GpApproximation::kExact, GpApproximation::kInducing}),
                                 &o->approximation),
           "exact or inducing"),
       kinematics::IntegerField("inducing_points", &points,
                                "an integer from 1 to " + std::to_string(kMaxModelMeasurements), 1,
                                static_cast<long long>(kMaxModelMeasurements)),
       kinematics::EnumField(
           "inducing_selection",
           NamesOf({InducingSelection::kStrided, InducingSelection::kPivotedCholesky}),
           &o->inducing_selection)});
  if (!map) return;  // BindFields said so
  if (o->approximation == GpApproximation::kExact) {
    for (const char* key : {"inducing_points", "inducing_selection"}) {
      if (gp[key]) r.Error(gp[key], path + "." + key, "only with approximation inducing");
    }
  } else if (!gp["inducing_points"]) {
    r.Error(gp, path + ".inducing_points", "missing required field (with approximation inducing)");
  } else if (points > 0) {
    o->inducing_points = static_cast<int>(points);
  }
}

// format, version, model, outputs, kernel and gp, every problem collected; base_urdf's text.
Header BindHeader(YamlReader& r, const YAML::Node& root) {
  Header h;
  ResidualModelOptions& o = h.options;
  const auto format = [](YamlReader& reader, const YAML::Node& v, const std::string& path) {
    const auto f = reader.String(v, path);
    if (f && *f != kFormat)
      reader.Error(v, path, std::string("expected ") + kFormat + ", got " + reader.Describe(v));
  };
  const auto kernel = [&o](YamlReader& reader, const YAML::Node& v, const std::string& path) {
    reader.BindFields(
        v, path,
        {kinematics::Required(
             kinematics::EnumField("type",
                                   std::vector<std::pair<std::string, KernelType>>{
                                       {"matern52", KernelType::kMatern52},
                                       {"squared-exponential", KernelType::kSquaredExponential}},
                                   &o.kernel),
             "matern52 or squared-exponential"),
         kinematics::Required(kinematics::BoolField("ard", &o.ard), "true or false"),
         kinematics::Required(kinematics::BoolField("shared", &o.gp.shared_kernel),
                              "true or false")});
  };
  long long version = kVersion;
  r.BindFields(
      root, "",
      {kinematics::Required(kinematics::CustomField("format", format), kFormat),
       kinematics::Required(
           kinematics::IntegerField("version", &version,
                                    std::to_string(kVersion) + " (the version of the " + kFormat +
                                        " format this twincal reads)",
                                    kVersion, kVersion),
           std::to_string(kVersion)),
       kinematics::Required(
           kinematics::EnumField(
               "model",
               NamesOf({ModelKind::kNonparametric, ModelKind::kHybrid, ModelKind::kParametric}),
               &h.kind),
           "nonparametric, hybrid or parametric"),
       kinematics::Required(kinematics::EnumField("outputs",
                                                  NamesOf({ResidualOutputs::kPositionRotation,
                                                           ResidualOutputs::kPositionQuaternion,
                                                           ResidualOutputs::kPosition}),
                                                  &o.outputs),
                            "position-rotation, position-quaternion or position"),
       kinematics::Required(kinematics::CustomField("kernel", kernel), "{type, ard, shared}"),
       kinematics::CustomField(
           "gp", [&o](YamlReader& reader, const YAML::Node& v,
                      const std::string& path) { BindGpSection(reader, v, path, &o); }),
       kinematics::Required(kinematics::ReadElsewhere("kernels"),
                            "one list of log-hyperparameters per kernel"),
       kinematics::Required(kinematics::StringField("base_urdf", &h.base_urdf, "a URDF text"),
                            "the URDF text of the calibrated geometry"),
       kinematics::ReadElsewhere("physics"), kinematics::ReadElsewhere("parameters"),
       kinematics::Required(kinematics::ReadElsewhere("measurements"),
                            "one row of q, position, quaternion and position_only per pose")});
  return h;
}

// The physics section's URDF texts, loaded (a broken one throws its own ModelError); the
// numbers are bound by BindPhysicsNumbers.
std::shared_ptr<ParametricEstimate> LoadPhysicsModels(YamlReader& r, const YAML::Node& ph,
                                                      const kinematics::RobotModel& base) {
  std::string nominal, load;
  r.BindFields(
      ph, "physics",
      {kinematics::ReadElsewhere("gravity"), kinematics::ReadElsewhere("phi"),
       kinematics::Required(kinematics::StringField("nominal_urdf", &nominal, "a URDF text"),
                            "the nominal URDF the physical terms are relative to"),
       kinematics::StringField("load_urdf", &load, "a URDF text")});
  if (nominal.empty()) return nullptr;  // not a mapping, or no nominal_urdf: recorded
  auto pb = std::make_shared<ParametricEstimate>();
  pb->model = base;
  pb->nominal = kinematics::LoadUrdfString(nominal, {}, r.source() + " (physics.nominal_urdf)");
  pb->load_model = load.empty()
                       ? pb->nominal
                       : kinematics::LoadUrdfString(load, {}, r.source() + " (physics.load_urdf)");
  for (const auto& [key, m] :
       {std::pair<const char*, const kinematics::RobotModel*>{"physics.nominal_urdf", &pb->nominal},
        {"physics.load_urdf", &pb->load_model}}) {
    if (m->num_joints() != base.num_joints()) {
      r.Error(ph, key,
              "expected a robot with " + std::to_string(base.num_joints()) +
                  " joints (as base_urdf), got " + std::to_string(m->num_joints()));
    }
  }
  pb->beams = BeamGeometry::Of(pb->load_model);
  return pb;
}

// physics.gravity (m/s^2, base frame) and physics.phi (the PhysicalLayout of n joints).
void BindPhysicsNumbers(YamlReader& r, const YAML::Node& ph, int n, ParametricEstimate* pb) {
  const int size = PhysicalLayout{n}.size();
  r.BindFields(
      ph, "physics",
      {kinematics::Required(
           kinematics::Vector3Field("gravity", &pb->gravity_base, "an acceleration in m/s^2"),
           "the gravity vector in the base frame"),
       kinematics::Required(kinematics::VectorField("phi", &pb->physics, "a physical term", size),
                            std::to_string(size) + " physical terms"),
       kinematics::ReadElsewhere("nominal_urdf"), kinematics::ReadElsewhere("load_urdf")});
  if (pb->physics.size() != size) pb->physics = Eigen::VectorXd::Zero(size);
}

// The kernels list: one list of log-hyperparameters per kernel, in place.
void BindKernels(YamlReader& r, const YAML::Node& ks, std::vector<Kernel>* kernels) {
  if (!ks.IsSequence() || ks.size() != kernels->size()) {
    r.Error(ks, "kernels",
            "expected a list of " + std::to_string(kernels->size()) + " kernels, got " +
                r.Describe(ks));
    return;
  }
  const auto in_range = [](double x) { return std::abs(x) <= kMaxLogHyperparameter; };
  for (size_t g = 0; g < kernels->size(); ++g) {
    Kernel& k = (*kernels)[g];
    const auto v = r.Numbers(ks[g], YamlReader::Index("kernels", g),
                             "a log-hyperparameter in [-" + Num(kMaxLogHyperparameter) + ", " +
                                 Num(kMaxLogHyperparameter) + "]",
                             in_range, k.num_params());
    if (v) k.set_log_params(Eigen::Map<const Eigen::VectorXd>(v->data(), v->size()));
  }
}

// One measurement row: q (n), position (3), quaternion w x y z (4), position_only; false
// (problems recorded) when it is bad.
bool BindMeasurement(YamlReader& r, const YAML::Node& row, const std::string& path, int n,
                     Measurement* m) {
  const auto v = r.Numbers(row, path, "a number (rad, m)", {}, n + 8);
  if (!v) return false;
  const Eigen::Quaterniond quat((*v)[n + 3], (*v)[n + 4], (*v)[n + 5], (*v)[n + 6]);
  if (!(quat.norm() > kMinQuaternionNorm)) {
    r.Error(row, path, "expected a non-zero orientation quaternion (w, x, y, z)");
    return false;
  }
  m->q = Eigen::Map<const Eigen::VectorXd>(v->data(), n);
  m->X_meas_tool.translation() = Eigen::Vector3d((*v)[n], (*v)[n + 1], (*v)[n + 2]);
  m->X_meas_tool.linear() = quat.normalized().toRotationMatrix();
  m->position_only = (*v)[n + 7] != 0.0;
  return true;
}

// The measurements list; the first kMaxReportedRows bad rows are reported, then a count.
std::vector<Measurement> BindMeasurements(YamlReader& r, const YAML::Node& rows, int n) {
  std::vector<Measurement> measurements;
  if (!rows.IsSequence() || rows.size() == 0 || rows.size() > kMaxModelMeasurements) {
    r.Error(rows, "measurements",
            "expected a list of 1 to " + std::to_string(kMaxModelMeasurements) + " rows, got " +
                r.Describe(rows));
    return measurements;
  }
  measurements.resize(rows.size());
  int bad = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (bad == kMaxReportedRows) {
      r.Error(rows[i], "measurements",
              "stopped at row " + std::to_string(i) + " of " + std::to_string(rows.size()) +
                  " after " + std::to_string(bad) + " bad rows");
      break;
    }
    if (!BindMeasurement(r, rows[i], YamlReader::Index("measurements", i), n, &measurements[i]))
      ++bad;
  }
  return measurements;
}

}  // namespace

// Three stages, each collecting every problem it finds before it throws: the header fields;
// the URDF texts (a broken URDF throws its own error, with its line inside the text); the
// numbers (kernels, physical terms, measurements), which need the robot's size.
CorrectedModel CorrectedModel::LoadString(const std::string& text, const std::string& path) {
  YamlReader r(path, kModelNumbers);
  const YAML::Node root = r.Parse(text);
  if (!root.IsMap()) {
    r.Error(1, "", "expected a mapping at the top level, got " + r.Describe(root));
    r.ThrowIfErrors();
  }
  const Header h = BindHeader(r, root);
  r.ThrowIfErrors();
  CorrectedModel out;
  out.kind_ = h.kind;
  const kinematics::RobotModel base =
      kinematics::LoadUrdfString(h.base_urdf, {}, path + " (base_urdf)");
  out.residual_ = std::make_shared<ResidualModel>(base, h.options);
  std::shared_ptr<ParametricEstimate> pb;
  if (const YAML::Node ph = root["physics"]) pb = LoadPhysicsModels(r, ph, base);
  r.ThrowIfErrors();
  if (pb) BindPhysicsNumbers(r, root["physics"], base.num_joints(), pb.get());
  std::vector<Kernel> kernels = out.residual_->kernels();
  BindKernels(r, root["kernels"], &kernels);
  std::vector<Measurement> measurements =
      BindMeasurements(r, root["measurements"], base.num_joints());
  r.ThrowIfErrors();
  if (pb) {
    out.residual_->SetBaseModel(base, [pb](const Eigen::VectorXd& q, const Eigen::VectorXd* prev) {
      return pb->PredictMeasurement(q, prev);
    });
  }
  out.residual_->SetKernels(std::move(kernels));  // no data yet: nothing is factorised
  // One batch factorisation at the saved hyperparameters; a parametric model needs no GP.
  out.residual_->SetMeasurements(std::move(measurements), out.kind_ != ModelKind::kParametric);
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
