// SPDX-License-Identifier: MIT
#include "twincal/calib/corrected_model.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <iomanip>
#include <sstream>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

constexpr char kFormat[] = "twincal-corrected-model";
constexpr int kVersion = 1;

std::string Num(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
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
     << ", shared: " << (o.gp.shared_kernel ? "true" : "false") << "}\nkernels:\n";
  for (const Kernel& k : r.kernels()) {
    os << "  - [";
    for (Eigen::Index i = 0; i < k.log_params().size(); ++i) {
      os << (i ? ", " : "") << Num(k.log_params()[i]);
    }
    os << "]\n";
  }
  os << "base_urdf: |\n";
  std::istringstream urdf(kinematics::ExportUrdf(calibrator.parametric()));
  for (std::string line; std::getline(urdf, line);) os << "  " << line << "\n";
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
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << os.str();
  if (!out) throw std::runtime_error(path + ": cannot write the model file");
}

CorrectedModel CorrectedModel::Load(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw kinematics::ModelError(path, 0, "", "cannot open the file for reading");
  } catch (const YAML::ParserException& e) {
    throw kinematics::ModelError(path, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  auto need = [&](const char* key) {
    const YAML::Node n = root[key];
    if (!n) throw kinematics::ModelError(path, 0, key, "missing required field");
    return n;
  };
  if (need("format").as<std::string>() != kFormat || need("version").as<int>() != kVersion) {
    throw kinematics::ModelError(path, root["format"].Mark().line + 1, "format",
                                 std::string("expected \"") + kFormat + "\" version 1");
  }
  CorrectedModel out;
  const std::string kind = need("model").as<std::string>();
  for (ModelKind k : {ModelKind::kNonparametric, ModelKind::kHybrid, ModelKind::kParametric}) {
    if (kind == ToString(k)) out.kind_ = k;
  }
  ResidualModelOptions o;
  const std::string outputs = need("outputs").as<std::string>();
  bool outputs_ok = false;
  for (ResidualOutputs r : {ResidualOutputs::kPositionRotation,
                            ResidualOutputs::kPositionQuaternion, ResidualOutputs::kPosition}) {
    if (outputs == ToString(r)) {
      o.outputs = r;
      outputs_ok = true;
    }
  }
  if (!outputs_ok) {
    throw kinematics::ModelError(path, root["outputs"].Mark().line + 1, "outputs",
                                 "expected position-rotation, position-quaternion or position");
  }
  const YAML::Node kernel = need("kernel");
  o.kernel = kernel["type"].as<std::string>() == "matern52" ? KernelType::kMatern52
                                                            : KernelType::kSquaredExponential;
  o.ard = kernel["ard"].as<bool>();
  o.gp.shared_kernel = kernel["shared"].as<bool>();
  const kinematics::RobotModel base =
      kinematics::LoadUrdfString(need("base_urdf").as<std::string>(), {}, path + " (base_urdf)");
  out.residual_ = std::make_shared<ResidualModel>(base, o);
  std::vector<Kernel> kernels = out.residual_->kernels();
  const YAML::Node ks = need("kernels");
  if (!ks.IsSequence() || ks.size() != kernels.size()) {
    throw kinematics::ModelError(path, ks.Mark().line + 1, "kernels",
                                 "expected " + std::to_string(kernels.size()) + " kernels");
  }
  for (size_t g = 0; g < kernels.size(); ++g) {
    const auto v = ks[g].as<std::vector<double>>();
    if (static_cast<int>(v.size()) != kernels[g].num_params()) {
      throw kinematics::ModelError(
          path, ks[g].Mark().line + 1, "kernels[" + std::to_string(g) + "]",
          "expected " + std::to_string(kernels[g].num_params()) + " log-hyperparameters");
    }
    kernels[g].set_log_params(Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()));
  }
  out.residual_->SetKernels(std::move(kernels));  // no data yet: nothing is factorised
  const int n = base.num_joints();
  std::vector<Measurement> measurements;
  for (const YAML::Node& row : need("measurements")) {
    const auto v = row.as<std::vector<double>>();
    if (static_cast<int>(v.size()) != n + 8) {
      throw kinematics::ModelError(path, row.Mark().line + 1, "measurements",
                                   "expected " + std::to_string(n + 8) + " numbers per row");
    }
    Measurement m;
    m.q = Eigen::Map<const Eigen::VectorXd>(v.data(), n);
    m.X_meas_tool.translation() = Eigen::Vector3d(v[n], v[n + 1], v[n + 2]);
    m.X_meas_tool.linear() =
        Eigen::Quaterniond(v[n + 3], v[n + 4], v[n + 5], v[n + 6]).normalized().toRotationMatrix();
    m.position_only = v[n + 7] != 0.0;
    measurements.push_back(std::move(m));
  }
  // One batch factorisation at the saved hyperparameters; a parametric model needs no GP.
  out.residual_->SetMeasurements(std::move(measurements), out.kind_ != ModelKind::kParametric);
  return out;
}

CorrectedPose CorrectedModel::Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  if (kind_ == ModelKind::kParametric) {
    CorrectedPose p;
    p.X_meas_tool = residual_->base_model().ToolPose(q);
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
    out[j].X_meas_tool = residual_->base_model().ToolPose(Q.col(j));
    out[j].mean = Eigen::VectorXd::Zero(p);
    if (what == PredictWhat::kMeanAndVariance) out[j].stddev = Eigen::VectorXd::Zero(p);
  }
  return out;
}

}  // namespace twincal::calib
