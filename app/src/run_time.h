// SPDX-License-Identifier: MIT
// Wall time a run will take, estimated from its sizes before anything starts, so that a run
// that would outlast the time it is given (a Slurm task's --time, a user's --time-limit) is
// refused at once (exit 2) with the figures, not killed at its wall limit hours later.
//
// With N = budget, M = pool size (doubled by refinement), G = output groups, d = joints,
// T = hold-out poses, the loop's work (docs/performance.md, "Time estimate"):
//   pool posterior   G M (N^2 / 2 + 10 N d)        rank-one updates of V, kernel rows
//   refits           sum over refits at k rows: G (S k^3 + k^2 M)   (S: fit starts)
//   hold-out score   G T N^2 / 2                   cached cross-kernel, one row a step
//   parametric       sum over refreshes at k measurements: 3 k (P + 10)^2, P the unknowns
//                    (geometry, frame, marker, physical terms), plus M (P + 10) for the pool's
//                    parametric variance (gp-ucb, ei); hybrid and parametric models
//   simulation       (N + 2 T) d twin settles (the Bullet twin; the kinematic source ~0)
// Each term is multiplied by a rate (seconds per unit of work) measured on the development
// machine (2 cores) from the phase timings of the shipped scenarios; the estimate is meant
// to be right within a factor of 2 to 3 there (docs/performance.md gives the comparison).
#pragma once

#include <string>

#include "scenario.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::app {

struct RunTimeEstimate {
  double pool_seconds = 0;
  double refit_seconds = 0;
  double score_seconds = 0;
  double parametric_seconds = 0;
  double simulation_seconds = 0;
  double total() const {
    return pool_seconds + refit_seconds + score_seconds + parametric_seconds +
           simulation_seconds;
  }
};

/// The estimate above for scenario `s` on the robot `nominal`.
RunTimeEstimate EstimateRunTime(const Scenario& s, const kinematics::RobotModel& nominal);

/// Throws std::invalid_argument when the estimate exceeds limit_seconds (> 0; <= 0: no
/// check): the message names the scenario file and `what_limit` (e.g. "--time-limit 1:00:00"),
/// gives the estimate and its largest parts, and which sizes to lower.
void CheckRunFitsInTime(const Scenario& s, const kinematics::RobotModel& nominal,
                        double limit_seconds, const std::string& what_limit);

/// Seconds of a Slurm-style duration: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS.
/// Throws std::invalid_argument naming `flag` for any other form or a zero duration.
double ParseDuration(const std::string& text, const std::string& flag);

/// "45 s", "12 min", "3.5 h", "2.1 days": a duration for messages.
std::string FormatDuration(double seconds);

}  // namespace twincal::app
