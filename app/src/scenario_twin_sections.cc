// SPDX-License-Identifier: MIT
// The scenario sections the twin simulates: distortions, sensor, environment, simulation.
#include "scenario_sections.h"
#include "twincal/twin/twin_options.h"

namespace twincal::app::scenario_internal {
namespace {

// distortions.geometric.values: a list of {d, a, alpha, theta} deltas per joint.
void BindGeometricValues(const YAML::Node& vals, const std::string& gp, SectionContext& ctx,
                         GeometricDistortion* out) {
  Checker& c = ctx.c;
  out->mode = GeometricDistortion::Mode::kValues;
  if (!vals.IsSequence()) {
    c.Error(vals, gp + ".values", "expected a list of {d, a, alpha, theta}, got " + Describe(vals));
    return;
  }
  ctx.JointList(vals, gp + ".values", vals.size());
  for (size_t i = 0; i < vals.size(); ++i) {
    const std::string ip = c.Index(gp + ".values", i);
    Eigen::Vector4d delta = Eigen::Vector4d::Zero();
    if (c.CheckMap(vals[i], ip, {"d", "a", "alpha", "theta"})) {
      const char* keys[] = {"d", "a", "alpha", "theta"};
      const char* units[] = {"a length in m", "a length in m", "an angle in rad",
                             "an angle in rad"};
      for (int k = 0; k < 4; ++k) c.BindNumber(vals[i], ip, keys[k], &delta[k], units[k]);
    }
    out->values.push_back(delta);
  }
}

void BindGeometric(const YAML::Node& g, SectionContext& ctx, GeometricDistortion* out) {
  Checker& c = ctx.c;
  const std::string gp = "distortions.geometric";
  if (!c.CheckMap(g, gp, {"bounds", "scale", "values"})) return;
  if (g["bounds"] && g["values"]) {
    c.Error(g, gp, "give either bounds (random errors) or values, not both");
  } else if (g["bounds"]) {
    out->mode = GeometricDistortion::Mode::kRandom;
    if (auto v = c.String(g["bounds"], gp + ".bounds", "a bounds file")) {
      out->bounds_file = ctx.Resolve(*v);
      if (!Exists(out->bounds_file))
        c.Error(g["bounds"], gp + ".bounds", "no such file: " + out->bounds_file);
    }
  } else if (const YAML::Node vals = g["values"]) {
    BindGeometricValues(vals, gp, ctx, out);
  } else {
    c.Error(g, gp, "expected bounds (a bounds file) or values");
  }
  if (g["scale"]) {
    if (g["values"]) c.Error(g["scale"], gp + ".scale", "only used with bounds");
    c.BindNumber(g, gp, "scale", &out->scale, "a non-negative factor", kNonNegative);
  }
}

void BindBending(const YAML::Node& b, SectionContext& ctx, BendingDistortion* out) {
  Checker& c = ctx.c;
  const std::string bp = "distortions.bending";
  if (!c.CheckMap(b, bp, {"stiffness", "segments"})) return;
  out->enabled = true;
  if (!b["stiffness"]) {
    c.Error(b, bp + ".stiffness", "required (N m/rad per link)");
  } else if (auto v = c.Numbers(b["stiffness"], bp + ".stiffness",
                                "a non-negative stiffness in N m/rad", kNonNegative)) {
    out->stiffness = *v;
    ctx.JointList(b["stiffness"], bp + ".stiffness", v->size());
  }
  c.BindInteger(b, bp, "segments", &out->segments, "1 or 2", 1, 2);
}

void BindBacklash(const YAML::Node& b, SectionContext& ctx, std::vector<double>* out) {
  Checker& c = ctx.c;
  const std::string bp = "distortions.backlash";
  if (!c.CheckMap(b, bp, {"joints"})) return;
  if (!b["joints"]) {
    c.Error(b, bp + ".joints", "required (total play per joint in rad)");
  } else if (auto v = c.Numbers(b["joints"], bp + ".joints",
                                "an angle in [0, 0.5) rad (the twin's range)",
                                [](double x) { return x >= 0 && x < twin::kMaxBacklashWidth; })) {
    *out = *v;
    ctx.JointList(b["joints"], bp + ".joints", v->size());
  }
}

}  // namespace

void BindDistortions(const YAML::Node& d, SectionContext& ctx, DistortionSpec* out) {
  Checker& c = ctx.c;
  if (!c.CheckMap(d, "distortions",
                  {"geometric", "encoder_offsets", "bending", "backlash", "payload"}))
    return;
  if (const YAML::Node g = d["geometric"]) BindGeometric(g, ctx, &out->geometric);
  if (const YAML::Node e = d["encoder_offsets"]) {
    if (auto v = c.Numbers(e, "distortions.encoder_offsets", "an angle in rad")) {
      out->encoder_offsets = *v;
      ctx.JointList(e, "distortions.encoder_offsets", v->size());
    }
  }
  if (const YAML::Node b = d["bending"]) BindBending(b, ctx, &out->bending);
  if (const YAML::Node b = d["backlash"]) BindBacklash(b, ctx, &out->backlash);
  if (const YAML::Node pl = d["payload"]) {
    c.BindFields(
        pl, "distortions.payload",
        {NumberField("mass", &out->payload.mass, "a non-negative mass in kg", kNonNegative),
         Vector3Field("com", &out->payload.p_tool_com, "a position in m")});
  }
}

void BindSensor(const YAML::Node& se, SectionContext& ctx, SensorSpec* out) {
  ctx.c.BindFields(
      se, "sensor",
      {EnumField<bool>("type", {{"pose", false}, {"position", true}}, &out->position_only),
       RenamedField("position_noise",
                    NumberField("sigma_position", &out->sigma_position,
                                "a non-negative standard deviation in m", kNonNegative)),
       NumberField("sigma_position", &out->sigma_position, "a non-negative standard deviation in m",
                   kNonNegative),
       RenamedField("rotation_noise",
                    NumberField("sigma_rotation", &out->sigma_rotation,
                                "a non-negative standard deviation in rad", kNonNegative)),
       NumberField("sigma_rotation", &out->sigma_rotation,
                   "a non-negative standard deviation in rad", kNonNegative),
       PoseField("X_meas_base", &out->X_meas_base),
       PoseField("X_tool_marker", &out->X_tool_marker)});
}

namespace {

void BindKeepOut(const YAML::Node& ko, Checker& c, std::vector<KeepOutBox>* out) {
  if (!ko.IsSequence()) {
    c.Error(ko, "environment.keep_out", "expected a list of {min, max} boxes, got " + Describe(ko));
    return;
  }
  for (size_t i = 0; i < ko.size(); ++i) {
    const std::string ip = c.Index("environment.keep_out", i);
    if (!c.CheckMap(ko[i], ip, {"min", "max"})) continue;
    KeepOutBox box;
    bool ok = true;
    for (const char* k : {"min", "max"}) {
      if (!ko[i][k]) {
        c.Error(ko[i], ip + "." + k, "required (corner in m, base frame)");
        ok = false;
      } else if (auto v = c.Vector3(ko[i][k], ip + "." + k, "a position in m")) {
        (std::string(k) == "min" ? box.min : box.max) = *v;
      } else {
        ok = false;
      }
    }
    if (ok && !(box.min.array() < box.max.array()).all())
      c.Error(ko[i], ip, "expected min < max on every axis");
    out->push_back(box);
  }
}

}  // namespace

void BindEnvironment(const YAML::Node& en, SectionContext& ctx, EnvironmentSpec* out) {
  Checker& c = ctx.c;
  const std::string ep = "environment";
  if (!c.CheckMap(en, ep, {"ground_height", "clearance", "keep_out", "gravity"})) return;
  if (en["ground_height"] && !en["ground_height"].IsNull()) {
    if (auto v = c.Number(en["ground_height"], "environment.ground_height",
                          "a height in m (or null for no ground)"))
      out->ground_height = *v;
  }
  c.BindNumber(en, ep, "clearance", &out->clearance, "a non-negative distance in m", kNonNegative);
  c.BindVector3(en, ep, "gravity", &out->gravity, "an acceleration in m/s^2");
  if (const YAML::Node ko = en["keep_out"]) BindKeepOut(ko, c, &out->keep_out);
}

void BindSimulation(const YAML::Node& si, SectionContext& ctx, SimulationSpec* out) {
  const int lo = twin::SimulationOptions{}.settle_steps;
  ctx.c.BindFields(
      si, "simulation",
      {IntegerField("max_steps", &out->max_steps,
                    "an integer in [" + std::to_string(lo) + ", 1000000] (steps)", lo, 1000000)});
}

}  // namespace twincal::app::scenario_internal
