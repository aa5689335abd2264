// SPDX-License-Identifier: MIT
// Validation of the calibrator's options and of the residual model's (the option structs of
// calibrator.h and residual_model.h).
#include <cmath>
#include <sstream>

#include "twincal/calib/calibrator.h"
#include "twincal/calib/residual_model.h"

namespace twincal::calib {
namespace {

bool Fail(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

bool PositiveFinite(double v) { return v > 0 && std::isfinite(v); }

}  // namespace

bool ResidualModelOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string sub;
  if (!fit.IsValid(&sub))
    os << "fit: " << sub;
  else if (fit_max_rows < 0)
    os << "fit_max_rows must be >= 0 (0: all rows), got " << fit_max_rows;
  else if (approximation != GpApproximation::kExact && approximation != GpApproximation::kInducing)
    os << "approximation must be exact or inducing, got " << static_cast<int>(approximation);
  else if (inducing_points < 1)
    os << "inducing_points must be >= 1, got " << inducing_points;
  else if (inducing_selection != InducingSelection::kStrided &&
           inducing_selection != InducingSelection::kPivotedCholesky)
    os << "inducing_selection must be strided or pivoted-cholesky, got "
       << static_cast<int>(inducing_selection);
  else if (approximation == GpApproximation::kInducing && fit_max_rows == 0)
    os << "fit_max_rows must be >= 1 with approximation inducing (the hyperparameters are "
          "fitted by an exact GP on that many strided rows; 0 would mean all of them), got 0";
  else if (!(refit_gate_nats >= 0 && refit_gate_nats <= 1e6))
    os << "refit_gate_nats must be in [0, 1e6] (0: no gate), got " << refit_gate_nats;
  else if (!PositiveFinite(initial_lengthscale) || !PositiveFinite(initial_signal_std) ||
           !PositiveFinite(initial_noise_std))
    os << "initial hyperparameters must be finite and > 0, got lengthscale " << initial_lengthscale
       << ", signal_std " << initial_signal_std << ", noise_std " << initial_noise_std;
  else if (!gp.IsValid(&sub))
    os << sub;
  else if (!(gp.gp.jitter_initial <= gp.gp.jitter_max))
    os << "gp.gp.jitter_initial must be <= jitter_max (the residual GP needs its jitter), got "
       << gp.gp.jitter_initial << " and " << gp.gp.jitter_max;
  return os.str().empty() || Fail(why, "ResidualModelOptions: " + os.str());
}

bool CalibratorOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string sub;
  if (budget < 1 || batch_size < 1)
    os << "budget and batch_size must be >= 1, got " << budget << " and " << batch_size;
  else if (refit_every < 0 || refit_until < 0 || parametric_every < 0)
    os << "refit_every, refit_until and parametric_every must be >= 0, got " << refit_every << ", "
       << refit_until << " and " << parametric_every;
  else if (metrics_every < 1)
    os << "metrics_every must be >= 1, got " << metrics_every;
  else if (!(stop_position_rms >= 0))
    os << "stop_position_rms must be >= 0 (0: off), got " << stop_position_rms;
  else if (max_gp_rows < 0)
    os << "max_gp_rows must be >= 0 (0: no cap), got " << max_gp_rows;
  else if (pool_threads < 1)
    os << "pool_threads must be >= 1, got " << pool_threads;
  else if (residual.approximation == GpApproximation::kInducing && max_gp_rows > 0 &&
           (residual.inducing_points > max_gp_rows || residual.fit_max_rows > max_gp_rows))
    os << "with residual.approximation inducing, residual.inducing_points ("
       << residual.inducing_points << ") and residual.fit_max_rows (" << residual.fit_max_rows
       << ") must be at most max_gp_rows (" << max_gp_rows
       << "): the inducing factor is m x m and the hyperparameter fit an exact GP";
  else if (!residual.IsValid(&sub) || !parametric.IsValid(&sub) || !pool.IsValid(&sub))
    os << sub;
  return os.str().empty() || Fail(why, "CalibratorOptions: " + os.str());
}

}  // namespace twincal::calib
