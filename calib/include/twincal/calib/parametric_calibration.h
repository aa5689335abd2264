// SPDX-License-Identifier: MIT
// Parametric kinematic calibration, all of it: include this for the whole API or the one
// header you need.
//   measurement_residual.h   the residual of one measurement and error statistics
//   calibration_summary.h    termination, costs, RMS errors, identifiability of a run
//   linear_calibration.h     the paper's linearized calibration (Lin-QP, iterated)
//   nonlinear_calibration.h  nonlinear least squares (Ceres) with nuisance frames, physical
//                            terms and priors
//   measurement_cost.h       the nonlinear cost of one measurement with its Jacobians
//   gravity_torques.h        static gravity torques (the loads of the compliance terms)
//   calibrated_urdf.h        export of the calibrated model as a corrected URDF
#pragma once

#include "twincal/calib/calibrated_urdf.h"
#include "twincal/calib/calibration_summary.h"
#include "twincal/calib/gravity_torques.h"
#include "twincal/calib/linear_calibration.h"
#include "twincal/calib/measurement_cost.h"
#include "twincal/calib/measurement_residual.h"
#include "twincal/calib/nonlinear_calibration.h"
