// SPDX-License-Identifier: MIT
// The scenario's calibrator section: model, residual GP, parametric step, schedule and pool.
#include <sstream>

#include "run_limits.h"
#include "scenario_sections.h"

namespace twincal::app::scenario_internal {
namespace {

const std::string kCp = "calibrator";

void BindPhysics(const YAML::Node& ph, Checker& c, calib::PhysicalTerms* t) {
  const std::string pp = kCp + ".physics";
  if (!ph.IsSequence()) {
    c.Error(ph, pp, "expected a list of physical terms, e.g. [link_bending, backlash]");
    return;
  }
  for (size_t i = 0; i < ph.size(); ++i) {
    const auto v = c.Enum(ph[i], pp + "[" + std::to_string(i) + "]",
                          {"joint_compliance", "link_bending", "payload", "backlash"});
    if (!v) continue;
    (*v == "joint_compliance" ? t->joint_compliance
     : *v == "link_bending"   ? t->link_bending
     : *v == "payload"        ? t->payload
                              : t->backlash) = true;
  }
}

void BindPriors(const YAML::Node& pr, SectionContext& ctx, calib::ParametricStepOptions* o) {
  Checker& c = ctx.c;
  const std::string pp = kCp + ".priors";
  auto& po = o->priors;
  const std::pair<const char*, double*> sigmas[] = {
      {"length", &po.length_m},
      {"angle", &po.angle_rad},
      {"encoder_offset", &po.encoder_offset_rad},
      {"X_meas_base_position", &po.X_meas_base_position_m},
      {"X_meas_base_rotation", &po.X_meas_base_rotation_rad},
      {"marker", &po.marker_m},
      {"compliance", &po.compliance},
      {"payload_mass", &po.payload_mass_kg},
      {"payload_moment", &po.payload_moment_kgm},
      {"backlash", &po.backlash_rad}};
  // The measurement frame's sigmas were tracker_position and tracker_rotation.
  const std::pair<const char*, const char*> renamed[] = {
      {"tracker_position", "X_meas_base_position"}, {"tracker_rotation", "X_meas_base_rotation"}};
  std::vector<std::string> keys = {"enabled", "bounds"};
  for (const auto& [key, out] : sigmas) keys.push_back(key);
  for (const auto& [old_key, key] : renamed) keys.push_back(old_key);
  if (!c.CheckMap(pr, pp, keys)) return;
  c.BindBool(pr, pp, "enabled", &o->use_priors);
  const std::string expected = "a positive standard deviation (SI units)";
  for (const auto& [old_key, key] : renamed) {
    for (const auto& [k, out] : sigmas)
      if (std::string(k) == key)
        c.BindField(pr, pp, RenamedField(old_key, NumberField(key, out, expected, kPositive)));
  }
  for (const auto& [key, out] : sigmas) c.BindNumber(pr, pp, key, out, expected, kPositive);
  if (pr["bounds"]) {
    if (auto v = c.String(pr["bounds"], pp + ".bounds", "a bounds file path")) {
      o->prior_bounds_file = ctx.Resolve(*v);
      if (!Exists(o->prior_bounds_file))
        c.Error(pr["bounds"], pp + ".bounds", "no such file: " + o->prior_bounds_file);
    }
  }
}

// The parametric step: method, nuisance frames, robust loss, physical terms, priors, payload.
void BindParametric(const YAML::Node& ca, SectionContext& ctx, calib::CalibratorOptions* o) {
  Checker& c = ctx.c;
  using Method = calib::ParametricStepOptions::Method;
  auto& p = o->parametric;
  c.BindEnum<Method>(ca, kCp, "parametric_method",
                     {{"nonlinear", Method::kNonlinear}, {"linearized", Method::kLinearized}},
                     &p.method);
  c.BindBool(ca, kCp, "estimate_encoder_offsets", &p.estimate_encoder_offsets);
  c.BindField(ca, kCp,
              RenamedField("estimate_tracker_frame",
                           BoolField("estimate_X_meas_base", &p.estimate_X_meas_base)));
  c.BindBool(ca, kCp, "estimate_X_meas_base", &p.estimate_X_meas_base);
  c.BindBool(ca, kCp, "full_posterior", &o->select_on_full_posterior);
  c.BindBool(ca, kCp, "estimate_marker", &p.estimate_p_tool_marker);
  c.BindNumber(ca, kCp, "huber_delta", &p.huber_delta,
               "a non-negative Huber scale (whitened units, 0: squared loss)", kNonNegative);
  if (const YAML::Node ph = ca["physics"]) BindPhysics(ph, c, &p.physics);
  if (const YAML::Node pr = ca["priors"]) BindPriors(pr, ctx, &p);
  c.BindBool(ca, kCp, "restart_physics", &p.restart_physics);
  c.BindBool(ca, kCp, "sensor_level", &p.sensor_level);
  c.BindNumber(ca, kCp, "payload_radius", &p.payload_radius_m,
               "a positive distance in m (the payload's centre of mass from the tool frame)",
               kPositive);
  if (const YAML::Node pg = ca["payload_guess"]) {
    c.BindFields(
        pg, kCp + ".payload_guess",
        {NumberField("mass", &p.payload_guess_mass, "a non-negative mass in kg", kNonNegative),
         RenamedField("com", Vector3Field("p_tool_com", &p.payload_guess_p_tool_com,
                                          "a position in m (tool frame)")),
         Vector3Field("p_tool_com", &p.payload_guess_p_tool_com, "a position in m (tool frame)")});
    const double r = p.payload_guess_p_tool_com.norm();
    if (p.physics.payload && p.payload_guess_mass > 0 && r > p.payload_radius_m) {
      std::ostringstream why;
      why << "the centre is " << r << " m from the tool frame, beyond calibrator.payload_radius ("
          << p.payload_radius_m << " m)";
      c.Error(pg, kCp + ".payload_guess.p_tool_com", why.str());
    }
  }
}

// The residual GP's kernel, schedule and hyperparameter fit.
void BindResidualAndSchedule(const YAML::Node& ca, Checker& c, calib::CalibratorOptions* o) {
  c.BindBool(ca, kCp, "shared_kernel", &o->residual.gp.shared_kernel);
  const std::string period = "a non-negative number of measurements";
  c.BindInteger(ca, kCp, "refit_every", &o->refit_every, period, 0, 1000000);
  c.BindInteger(ca, kCp, "refit_until", &o->refit_until, period, 0, 1000000);
  c.BindInteger(ca, kCp, "parametric_every", &o->parametric_every, period, 0, 1000000);
  c.BindInteger(ca, kCp, "metrics_every", &o->metrics_every, "a positive number of measurements", 1,
                1000000);
  c.BindInteger(ca, kCp, "hyperparameter_starts", &o->residual.fit.num_starts,
                "a positive number of starts", 1, 100);
  c.BindNumber(ca, kCp, "refit_gate", &o->residual.refit_gate_nats,
               "a likelihood gain in nats, 0 to 1e6 (0: no gate)",
               [](double v) { return v >= 0 && v <= 1e6; });
  c.BindNumber(ca, kCp, "initial_lengthscale", &o->residual.initial_lengthscale,
               "a positive lengthscale in rad", kPositive);
  if (ca["lengthscale_bounds"]) {
    const std::string path = kCp + ".lengthscale_bounds";
    if (auto v = c.Numbers(ca["lengthscale_bounds"], path, "a positive lengthscale in rad",
                           kPositive, 2)) {
      if ((*v)[0] > (*v)[1]) {
        std::ostringstream got;
        got << "expected [min, max] with min <= max, got [" << (*v)[0] << ", " << (*v)[1] << "]";
        c.Error(ca["lengthscale_bounds"], path, got.str());
      } else {
        o->residual.fit.bounds.lengthscale_min = (*v)[0];
        o->residual.fit.bounds.lengthscale_max = (*v)[1];
      }
    }
  }
  c.BindNumber(ca, kCp, "initial_noise_std", &o->residual.initial_noise_std,
               "a positive standard deviation (normalised units)", kPositive);
  c.BindNumber(ca, kCp, "stop_position_rms", &o->stop_position_rms,
               "a non-negative position error in m", kNonNegative);
}

const std::function<bool(double)> kFraction = [](double x) { return x > 0 && x <= 1; };

// calibrator.pool.refine: true/false, or a mapping (enabled unless it says otherwise).
void BindRefine(Checker& c, const YAML::Node& rf, const std::string& rp,
                calib::PoolRefinementOptions* r) {
  if (rf.IsScalar()) {
    if (auto v = c.Bool(rf, rp)) r->enabled = *v;
    return;
  }
  const bool enabled_before = r->enabled;
  r->enabled = true;
  if (!c.BindFields(rf, rp,
                    {BoolField("enabled", &r->enabled),
                     IntegerField("centers", &r->centers,
                                  "a positive number of candidates refined per round", 1, 100000),
                     IntegerField("per_center", &r->per_center,
                                  "a positive number of perturbations per centre", 1, 100000),
                     NumberField("radius", &r->radius,
                                 "a fraction of each joint's pool range in (0, 1]", kFraction)}))
    r->enabled = enabled_before;  // not a mapping: nothing bound
}

void BindPool(const YAML::Node& pool, Checker& c, calib::CandidatePoolOptions* o,
              calib::PoolStorage* storage) {
  c.BindFields(
      pool, kCp + ".pool",
      {IntegerField("size", &o->size, "a positive number of candidates", 1, kMaxPoolSize),
       NumberField("range_fraction", &o->range_fraction, "a fraction in (0, 1]", kFraction),
       IntegerField("max_draws_factor", &o->max_draws_factor,
                    "a positive factor (draws per candidate wanted)", 1, 200),
       EnumField(
           "storage",
           {{"float64", calib::PoolStorage::kFloat64}, {"float32", calib::PoolStorage::kFloat32}},
           storage),
       CustomField("refine", [o](Checker& checker, const YAML::Node& rf, const std::string& path) {
         BindRefine(checker, rf, path, &o->refine);
       })});
}

}  // namespace

void BindCalibrator(const YAML::Node& ca, SectionContext& ctx, calib::CalibratorOptions* o) {
  Checker& c = ctx.c;
  if (!c.CheckMap(ca, kCp,
                  {"model",
                   "outputs",
                   "kernel",
                   "ard",
                   "shared_kernel",
                   "refit_every",
                   "refit_until",
                   "parametric_every",
                   "hyperparameter_starts",
                   "refit_gate",
                   "initial_lengthscale",
                   "lengthscale_bounds",
                   "initial_noise_std",
                   "stop_position_rms",
                   "metrics_every",
                   "pool",
                   "estimate_encoder_offsets",
                   "estimate_tracker_frame",
                   "estimate_X_meas_base",
                   "estimate_marker",
                   "full_posterior",
                   "huber_delta",
                   "parametric_method",
                   "physics",
                   "priors",
                   "payload_guess",
                   "payload_radius",
                   "restart_physics",
                   "sensor_level"}))
    return;
  using calib::ModelKind;
  using calib::ResidualOutputs;
  c.BindEnum<ModelKind>(ca, kCp, "model",
                        {{"nonparametric", ModelKind::kNonparametric},
                         {"hybrid", ModelKind::kHybrid},
                         {"parametric", ModelKind::kParametric}},
                        &o->model);
  c.BindEnum<ResidualOutputs>(ca, kCp, "outputs",
                              {{"position-rotation", ResidualOutputs::kPositionRotation},
                               {"position-quaternion", ResidualOutputs::kPositionQuaternion},
                               {"position", ResidualOutputs::kPosition}},
                              &o->residual.outputs);
  c.BindEnum<calib::KernelType>(
      ca, kCp, "kernel",
      {{"se", calib::KernelType::kSquaredExponential}, {"matern52", calib::KernelType::kMatern52}},
      &o->residual.kernel);
  c.BindBool(ca, kCp, "ard", &o->residual.ard);
  BindParametric(ca, ctx, o);
  BindResidualAndSchedule(ca, c, o);
  if (const YAML::Node pool = ca["pool"]) BindPool(pool, c, &o->pool, &o->pool_storage);
}

}  // namespace twincal::app::scenario_internal
