// SPDX-License-Identifier: MIT
// The strategies' options: GP-UCB's beta_t schedule and the range checks (IsValid).
#include "twincal/calib/strategy.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace twincal::calib {

double BetaSchedule::operator()(int t, int d, double r_domain) const {
  const double rr = r > 0.0 ? r : r_domain;
  const double tt = static_cast<double>(std::max(t, 1));
  const double b1 = 2.0 * std::log(tt * tt * 2.0 * M_PI * M_PI / (3.0 * delta));
  const double b2 =
      2.0 * d * std::log(tt * tt * d * a * b * rr * std::sqrt(std::log(4.0 * d / delta)));
  return scale * std::max(b1 + b2, 0.0);
}

namespace {

bool Fail(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

}  // namespace

bool BetaSchedule::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(delta > 0 && delta < 1))
    os << "delta must be in (0, 1), got " << delta;
  else if (!(a > 0) || !(b > 0))
    os << "a and b must be > 0, got " << a << " and " << b;
  else if (!(r >= 0) || !std::isfinite(r))
    os << "r must be >= 0 (0: from the pool), got " << r;
  else if (!(scale >= 0) || !std::isfinite(scale))
    os << "scale must be >= 0, got " << scale;
  return os.str().empty() || Fail(why, "BetaSchedule: " + os.str());
}

bool IvrOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (reference_size < 1 || reference_size > 65536)
    os << "reference_size must be in [1, 65536], got " << reference_size;
  else if (!reference.allFinite())
    os << "reference configurations must be finite";
  else if (box.size() > 0 && (box.cols() != 2 || !box.allFinite() ||
                              !(box.col(0).array() <= box.col(1).array()).all()))
    os << "box must be d x 2 finite [min, max] with min <= max, got " << box.rows() << " x "
       << box.cols();
  return os.str().empty() || Fail(why, "IvrOptions: " + os.str());
}

bool StrategyOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string sub;
  if (!(ei_xi >= 0) || !std::isfinite(ei_xi))
    os << "ei_xi must be >= 0, got " << ei_xi;
  else if (d_optimal_initial < 0)
    os << "d_optimal_initial must be >= 0, got " << d_optimal_initial;
  else if (!beta.IsValid(&sub) || !ivr.IsValid(&sub))
    os << sub;
  return os.str().empty() || Fail(why, "StrategyOptions: " + os.str());
}

}  // namespace twincal::calib
