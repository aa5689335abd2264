// SPDX-License-Identifier: MIT
// The scenario's strategy section (with its integrated-variance reference) and test set.
#include <optional>

#include "run_limits.h"
#include "scenario_sections.h"
#include "twincal/calib/strategy.h"

namespace twincal::app::scenario_internal {
namespace {

// strategy.ivr.box: {min: [rad per joint], max: [...]}.
void BindIvrBox(const YAML::Node& bx, const std::string& bp, SectionContext& ctx,
                Eigen::MatrixXd* box) {
  Checker& c = ctx.c;
  if (!c.CheckMap(bx, bp, {"min", "max"})) return;
  std::optional<std::vector<double>> lo, hi;
  for (const char* key : {"min", "max"}) {
    if (!bx[key]) {
      c.Error(bx, bp + "." + key, "required (a joint value in rad per joint)");
      continue;
    }
    auto v = c.Numbers(bx[key], bp + "." + key, "a joint value in rad");
    if (v) ctx.JointList(bx[key], bp + "." + key, v->size());
    (std::string(key) == "min" ? lo : hi) = v;
  }
  if (lo && hi && lo->size() == hi->size()) {
    box->resize(static_cast<Eigen::Index>(lo->size()), 2);
    for (size_t i = 0; i < lo->size(); ++i) {
      if ((*lo)[i] > (*hi)[i])
        c.Error(bx["max"], c.Index(bp + ".max", i),
                "expected max >= min (" + std::to_string((*lo)[i]) + "), got " +
                    std::to_string((*hi)[i]));
      (*box)(i, 0) = (*lo)[i];
      (*box)(i, 1) = (*hi)[i];
    }
  } else if (lo && hi) {
    c.Error(bx["max"], bp + ".max", "expected as many values as min");
  }
}

// strategy.ivr.configurations: a non-empty list of configurations (n x M reference).
void BindIvrConfigurations(const YAML::Node& cf, const std::string& cp, SectionContext& ctx,
                           Eigen::MatrixXd* reference) {
  Checker& c = ctx.c;
  if (!cf.IsSequence() || cf.size() == 0) {
    c.Error(cf, cp, "expected a non-empty list of configurations (lists of rad)");
    return;
  }
  std::vector<std::vector<double>> qs;
  for (size_t j = 0; j < cf.size(); ++j) {
    if (auto v = c.Numbers(cf[j], c.Index(cp, j), "a joint value in rad")) {
      ctx.JointList(cf[j], c.Index(cp, j), v->size());
      if (!qs.empty() && v->size() != qs.front().size()) continue;  // named above
      qs.push_back(*v);
    }
  }
  if (qs.size() == cf.size()) {
    reference->resize(static_cast<Eigen::Index>(qs.front().size()),
                      static_cast<Eigen::Index>(qs.size()));
    for (size_t j = 0; j < qs.size(); ++j)
      reference->col(j) = Eigen::Map<const Eigen::VectorXd>(qs[j].data(), qs[j].size());
  }
}

void BindIvr(const YAML::Node& iv, SectionContext& ctx, calib::IvrOptions* o) {
  Checker& c = ctx.c;
  const std::string ip = "strategy.ivr";
  if (!c.CheckMap(iv, ip, {"reference_size", "box", "configurations"})) return;
  c.BindInteger(iv, ip, "reference_size", &o->reference_size,
                "a number of reference configurations", 1, 65536);
  if (iv["box"] && iv["configurations"])
    c.Error(iv["configurations"], ip + ".configurations",
            "give either box or configurations, not both");
  if (const YAML::Node bx = iv["box"]) BindIvrBox(bx, ip + ".box", ctx, &o->box);
  if (const YAML::Node cf = iv["configurations"])
    BindIvrConfigurations(cf, ip + ".configurations", ctx, &o->reference);
}

void BindBeta(const YAML::Node& be, Checker& c, calib::BetaSchedule* o) {
  c.BindFields(be, "strategy.beta",
               {NumberField("delta", &o->delta, "a probability in (0, 1)",
                            [](double x) { return x > 0 && x < 1; }),
                NumberField("a", &o->a, "a positive constant", kPositive),
                NumberField("b", &o->b, "a positive constant", kPositive),
                NumberField("r", &o->r, "a non-negative domain side in rad (0: from the pool)",
                            kNonNegative),
                NumberField("scale", &o->scale, "a non-negative factor", kNonNegative)});
}

}  // namespace

void BindStrategy(const YAML::Node& st, SectionContext& ctx, calib::StrategyOptions* o,
                  int* batch_size) {
  Checker& c = ctx.c;
  const std::string sp = "strategy";
  if (!c.CheckMap(st, sp,
                  {"name", "batch_size", "beta", "mean_term", "ei_xi", "d_optimal_initial",
                   "d_optimal_dh", "ivr"}))
    return;
  if (st["name"]) {
    if (auto v = c.Enum(st["name"], sp + ".name", calib::StrategyNames())) o->name = *v;
  }
  c.BindInteger(st, sp, "batch_size", batch_size, "a positive number of poses per round", 1, 10000);
  using calib::UcbMeanTerm;
  c.BindEnum<UcbMeanTerm>(st, sp, "mean_term",
                          {{"absolute", UcbMeanTerm::kAbsolute},
                           {"literal", UcbMeanTerm::kLiteral},
                           {"none", UcbMeanTerm::kNone}},
                          &o->mean_term);
  c.BindNumber(st, sp, "ei_xi", &o->ei_xi, "a non-negative margin", kNonNegative);
  c.BindInteger(st, sp, "d_optimal_initial", &o->d_optimal_initial,
                "a non-negative number of poses", 0, 1000000);
  c.BindBool(st, sp, "d_optimal_dh", &o->d_optimal_dh);
  if (const YAML::Node iv = st["ivr"]) BindIvr(iv, ctx, &o->ivr);
  if (const YAML::Node be = st["beta"]) BindBeta(be, c, &o->beta);
}

namespace {

void BindTestLine(const YAML::Node& ln, SectionContext& ctx, TestLineSpec* l) {
  Checker& c = ctx.c;
  const std::string lp = "test_set.line";
  if (ln.IsScalar()) {
    if (auto v = c.Bool(ln, lp)) l->enabled = *v;
    return;
  }
  if (!c.CheckMap(ln, lp, {"points", "length", "direction", "center_q"})) return;
  c.BindInteger(ln, lp, "points", &l->points, "at least 2 points", 2, kMaxLinePoints);
  c.BindNumber(ln, lp, "length", &l->length, "a positive length in m", kPositive);
  if (ln["direction"]) {
    if (auto v = c.Vector3(ln["direction"], lp + ".direction", "a direction component")) {
      if (v->norm() == 0)
        c.Error(ln["direction"], lp + ".direction", "expected a non-zero vector");
      else
        l->direction = v->normalized();
    }
  }
  if (ln["center_q"]) {
    if (auto v = c.Numbers(ln["center_q"], lp + ".center_q", "a joint value in rad")) {
      l->center_q = *v;
      ctx.JointList(ln["center_q"], lp + ".center_q", v->size());
    }
  }
}

}  // namespace

void BindTestSet(const YAML::Node& ts, SectionContext& ctx, TestSetSpec* out) {
  ctx.c.BindFields(
      ts, "test_set",
      {IntegerField("size", &out->random_size, "a non-negative number of poses", 0, kMaxTestSize),
       IntegerField("seed", &out->seed, "a positive integer (0: derived)", 0),
       CustomField("line", [&](Checker&, const YAML::Node& ln, const std::string&) {
         BindTestLine(ln, ctx, &out->line);
       })});
}

}  // namespace twincal::app::scenario_internal
