// SPDX-License-Identifier: MIT
// The scenario sections the twin simulates: distortions, sensor, environment, simulation,
// read into the twin's own options (twin/twin_options.h). Where the scenario's layout is the
// twin options file's (payload, sensor, simulation), the twin's field tables are bound, so a
// new twin option is readable here with no change; per-joint lists and keep-out corners keep
// the scenario's syntax and are converted as they are read.
#include <algorithm>
#include <functional>

#include "scenario_sections.h"
#include "twincal/twin/options_yaml.h"

namespace twincal::app::scenario_internal {
namespace {

// distortions.geometric.values: a list of {d, a, alpha, theta} deltas per joint, the twin's
// DH delta (4 per joint).
void BindGeometricValues(const YAML::Node& vals, const std::string& gp, SectionContext& ctx,
                         twin::GeometricPerturbation* out) {
  Checker& c = ctx.c;
  out->parameters = twin::GeometricPerturbation::Parameters::kDh;
  if (!vals.IsSequence()) {
    c.Error(vals, gp + ".values", "expected a list of {d, a, alpha, theta}, got " + Describe(vals));
    return;
  }
  ctx.JointList(vals, gp + ".values", vals.size());
  out->delta = Eigen::VectorXd::Zero(4 * static_cast<Eigen::Index>(vals.size()));
  for (size_t i = 0; i < vals.size(); ++i) {
    const std::string ip = c.Index(gp + ".values", i);
    if (!c.CheckMap(vals[i], ip, {"d", "a", "alpha", "theta"})) continue;
    const char* keys[] = {"d", "a", "alpha", "theta"};
    const char* units[] = {"a length in m", "a length in m", "an angle in rad", "an angle in rad"};
    for (int k = 0; k < 4; ++k)
      c.BindNumber(vals[i], ip, keys[k], &out->delta[4 * static_cast<Eigen::Index>(i) + k],
                   units[k]);
  }
}

// distortions.geometric.origin: {length, angle}, half-widths of uniform errors in every joint
// origin's x y z (m) and roll pitch yaw (rad) and in the tool transform's, for any robot (the
// twin's `parameters: origin` with bounds of size 7 n + 6). The joints' angle offsets are not
// drawn: encoder_offsets gives those.
void BindOriginBounds(const YAML::Node& o, const std::string& gp, SectionContext& ctx,
                      twin::GeometricPerturbation* out) {
  Checker& c = ctx.c;
  const std::string op = gp + ".origin";
  if (!c.CheckMap(o, op, {"length", "angle"})) return;
  double length_m = 0, angle_rad = 0;
  for (const char* key : {"length", "angle"})
    if (!o[key]) c.Error(o, op + "." + key, "required");
  c.BindNumber(o, op, "length", &length_m, "a half-width in m, >= 0", kNonNegative);
  c.BindNumber(o, op, "angle", &angle_rad, "a half-width in rad, >= 0", kNonNegative);
  out->parameters = twin::GeometricPerturbation::Parameters::kOrigin;
  ctx.robot_steps.push_back([out, length_m, angle_rad](const kinematics::RobotModel& model) {
    const int n = model.num_joints();
    constexpr int kPer = kinematics::RobotModel::kParamsPerJoint;
    Eigen::VectorXd bounds = Eigen::VectorXd::Zero(model.num_origin_parameters());
    for (int i = 0; i <= n; ++i) {  // joint origins, then the tool transform
      bounds.segment<3>(kPer * i).setConstant(length_m);
      bounds.segment<3>(kPer * i + 3).setConstant(angle_rad);
    }
    out->bounds = bounds;
  });
}

void BindGeometric(const YAML::Node& g, SectionContext& ctx, twin::GeometricPerturbation* out) {
  Checker& c = ctx.c;
  const std::string gp = "distortions.geometric";
  if (!c.CheckMap(g, gp, {"bounds", "scale", "values", "origin"})) return;
  const int given = (g["bounds"] ? 1 : 0) + (g["values"] ? 1 : 0) + (g["origin"] ? 1 : 0);
  if (given > 1) {
    c.Error(g, gp,
            "give one of bounds (random DH errors), origin (random joint-origin errors) or "
            "values, not several");
  } else if (g["origin"]) {
    BindOriginBounds(g["origin"], gp, ctx, out);
  } else if (g["bounds"]) {
    out->parameters = twin::GeometricPerturbation::Parameters::kDh;
    if (auto v = c.String(g["bounds"], gp + ".bounds", "a bounds file")) {
      out->bounds_file = ctx.Resolve(*v);
      if (!Exists(out->bounds_file))
        c.Error(g["bounds"], gp + ".bounds", "no such file: " + out->bounds_file);
    }
  } else if (const YAML::Node vals = g["values"]) {
    BindGeometricValues(vals, gp, ctx, out);
  } else {
    c.Error(g, gp, "expected bounds (a DH bounds file), origin ({length, angle}) or values");
  }
  if (g["scale"]) {
    if (g["values"]) c.Error(g["scale"], gp + ".scale", "only used with bounds or origin");
    c.BindNumber(g, gp, "scale", &out->scale, "a non-negative factor", kNonNegative);
  }
}

// A per-joint list of the scenario (joints with a value > 0 get a twin entry): checked against
// the robot, and converted once it is loaded by make(model, joint index, value).
template <typename Entry>
void PerJointEntries(const YAML::Node& n, const std::string& path,
                     const std::vector<double>& values, SectionContext& ctx,
                     std::vector<Entry>* out,
                     std::function<Entry(const kinematics::RobotModel&, size_t, double)> make) {
  ctx.JointList(n, path, values.size());
  ctx.needs_bullet =
      ctx.needs_bullet || std::any_of(values.begin(), values.end(), [](double x) { return x > 0; });
  ctx.robot_steps.push_back([values, out, make](const kinematics::RobotModel& model) {
    if (values.size() != static_cast<size_t>(model.num_joints())) return;
    for (size_t i = 0; i < values.size(); ++i)
      if (values[i] > 0) out->push_back(make(model, i, values[i]));
  });
}

// distortions.bending: a stiffness per joint, the twin's LinkBending of the link it moves.
void BindBending(const YAML::Node& b, SectionContext& ctx, std::vector<twin::LinkBending>* out) {
  Checker& c = ctx.c;
  const std::string bp = "distortions.bending";
  if (!c.CheckMap(b, bp, {"stiffness", "segments"})) return;
  if (!b["stiffness"]) {
    c.Error(b, bp + ".stiffness", "required (N m/rad per link)");
  } else if (auto v = c.Numbers(b["stiffness"], bp + ".stiffness",
                                "a non-negative stiffness in N m/rad", kNonNegative)) {
    PerJointEntries<twin::LinkBending>(b["stiffness"], bp + ".stiffness", *v, ctx, out,
                                       [](const kinematics::RobotModel& model, size_t i, double k) {
                                         twin::LinkBending lb;  // the body joint i moves
                                         lb.link = model.bodies()[i + 1].name;
                                         lb.stiffness = k;
                                         return lb;
                                       });
  }
  int segments = 1;
  c.BindInteger(b, bp, "segments", &segments, "1 or 2", 1, 2);
  if (segments != 1)
    c.Warning(b["segments"], bp + ".segments",
              "has no effect: the twin bends each link at one hinge (docs/twin_options.md)");
}

// distortions.backlash.joints: a play per joint, the twin's JointBacklash of that joint.
void BindBacklash(const YAML::Node& b, SectionContext& ctx, std::vector<twin::JointBacklash>* out) {
  Checker& c = ctx.c;
  const std::string bp = "distortions.backlash";
  if (!c.CheckMap(b, bp, {"joints"})) return;
  if (!b["joints"]) {
    c.Error(b, bp + ".joints", "required (total play per joint in rad)");
  } else if (auto v = c.Numbers(b["joints"], bp + ".joints",
                                "an angle in [0, 0.5) rad (the twin's range)",
                                [](double x) { return x >= 0 && x < twin::kMaxBacklashWidth; })) {
    PerJointEntries<twin::JointBacklash>(
        b["joints"], bp + ".joints", *v, ctx, out,
        [](const kinematics::RobotModel& model, size_t i, double width) {
          twin::JointBacklash jb;
          jb.joint = model.joints()[i].name;
          jb.width = width;
          return jb;
        });
  }
}

// The twin's table with the scenario's earlier key names in front (RenamedField: read with a
// deprecation warning; the new key wins when both are given).
std::vector<Field> WithOldNames(std::vector<Field> table,
                                const std::vector<std::pair<const char*, const char*>>& renames) {
  std::vector<Field> fields;
  for (const auto& [old_key, new_key] : renames)
    fields.push_back(RenamedField(old_key, table, new_key));
  fields.insert(fields.end(), table.begin(), table.end());
  return fields;
}

}  // namespace

void BindDistortions(const YAML::Node& d, SectionContext& ctx, twin::TwinOptions* out) {
  Checker& c = ctx.c;
  c.BindFields(
      d, "distortions",
      {CustomField("geometric",
                   [&](Checker&, const YAML::Node& g, const std::string&) {
                     BindGeometric(g, ctx, &out->geometric);
                   }),
       CustomField("encoder_offsets",
                   [&](Checker&, const YAML::Node& e, const std::string& path) {
                     if (auto v = c.Numbers(e, path, "an angle in rad")) {
                       out->encoder_offsets.values =
                           Eigen::Map<const Eigen::VectorXd>(v->data(), v->size());
                       ctx.JointList(e, path, v->size());
                     }
                   }),
       CustomField("bending", [&](Checker&, const YAML::Node& b,
                                  const std::string&) { BindBending(b, ctx, &out->bending); }),
       CustomField("backlash", [&](Checker&, const YAML::Node& b,
                                   const std::string&) { BindBacklash(b, ctx, &out->backlash); }),
       CustomField("payload", [&](Checker&, const YAML::Node& p, const std::string& path) {
         if (c.BindFields(
                 p, path,
                 WithOldNames(twin::PayloadFields(&out->payload), {{"com", "p_tool_com"}})))
           CheckPart(out->payload, p, path, c);
       })});
}

void BindSensor(const YAML::Node& se, SectionContext& ctx, twin::SensorOptions* out) {
  const std::vector<Field> fields =
      WithOldNames(twin::SensorFields(out), {{"type", "kind"},
                                             {"position_noise", "sigma_position"},
                                             {"rotation_noise", "sigma_rotation"}});
  if (ctx.c.BindFields(se, "sensor", fields)) CheckPart(*out, se, "sensor", ctx.c);
}

namespace {

// environment.keep_out: {min, max} corners (base frame), the twin's axis-aligned KeepOutBox.
void BindKeepOut(const YAML::Node& ko, Checker& c, std::vector<twin::KeepOutBox>* out) {
  if (!ko.IsSequence()) {
    c.Error(ko, "environment.keep_out", "expected a list of {min, max} boxes, got " + Describe(ko));
    return;
  }
  for (size_t i = 0; i < ko.size(); ++i) {
    const std::string ip = c.Index("environment.keep_out", i);
    if (!c.CheckMap(ko[i], ip, {"min", "max"})) continue;
    Eigen::Vector3d corner[2];
    bool ok = true;
    for (int k = 0; k < 2; ++k) {
      const char* key = k == 0 ? "min" : "max";
      if (!ko[i][key]) {
        c.Error(ko[i], ip + "." + key, "required (corner in m, base frame)");
        ok = false;
      } else if (auto v = c.Vector3(ko[i][key], ip + "." + key, "a position in m")) {
        corner[k] = *v;
      } else {
        ok = false;
      }
    }
    if (!ok) continue;
    if (!(corner[0].array() < corner[1].array()).all()) {
      c.Error(ko[i], ip, "expected min < max on every axis");
      continue;
    }
    twin::KeepOutBox box;
    box.name = "keep_out[" + std::to_string(i) + "]";
    box.X_base_box.translation() = 0.5 * (corner[0] + corner[1]);
    box.size = corner[1] - corner[0];
    out->push_back(box);
  }
}

}  // namespace

void BindEnvironment(const YAML::Node& en, SectionContext& ctx, twin::TwinOptions* out) {
  Checker& c = ctx.c;
  twin::EnvironmentOptions& env = out->environment;
  double clearance = 0.0;
  const bool bound = c.BindFields(
      en, "environment",
      {CustomField("ground_height",
                   [&](Checker&, const YAML::Node& h, const std::string& path) {
                     if (h.IsNull()) return;
                     if (auto v = c.Number(h, path, "a height in m (or null for no ground)")) {
                       env.ground = true;
                       env.ground_height = *v;
                     }
                   }),
       NumberField("clearance", &clearance, "a non-negative distance in m", kNonNegative),
       CustomField("keep_out", [&](Checker&, const YAML::Node& ko,
                                   const std::string&) { BindKeepOut(ko, c, &env.keep_out); }),
       Vector3Field("gravity", &out->simulation.gravity, "an acceleration in m/s^2")});
  if (clearance > 0)
    c.Warning(en["clearance"], "environment.clearance",
              "has no effect: the simulators check contact, with no margin");
  if (bound) CheckPart(env, en, "environment", c);
}

void BindSimulation(const YAML::Node& si, SectionContext& ctx, twin::SimulationOptions* out) {
  // The twin's simulation table; gravity is the scenario's environment.gravity.
  if (ctx.c.BindFields(si, "simulation",
                       kinematics::WithoutFields(twin::SimulationFields(out), {"gravity"})))
    CheckPart(*out, si, "simulation", ctx.c);
}

}  // namespace twincal::app::scenario_internal
