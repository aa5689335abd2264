# SPDX-License-Identifier: MIT
twincal_add_library(calib
  SOURCES
    src/kernel.cc
    src/gaussian_process.cc
    src/multi_output_gp.cc
    src/hyperparameter_fit.cc
    src/dense_cholesky.cc
    src/large_buffer.cc
    src/pool_posterior.cc
    src/prediction_cache.cc
    src/geometric_parameters.cc
    src/parameter_bounds.cc
    src/bounded_least_squares.cc
    src/identifiability.cc
    src/parametric_calibration.cc
    src/residual_model.cc
    src/candidate_pool.cc
    src/candidate_refinement.cc
    src/integrated_variance.cc
    src/strategy.cc
    src/active_session.cc
    src/calibrator.cc
    src/parametric_posterior.cc
    src/parametric_refresh.cc
    src/physical_model.cc
    src/measurement_csv.cc
    src/corrected_model.cc
  PUBLIC_DEPS Eigen3::Eigen LBFGSpp::LBFGSpp Threads::Threads twincal::kinematics Ceres::ceres
              SuiteSparse::spqr
  PRIVATE_DEPS yaml-cpp::yaml-cpp PkgConfig::OPENBLAS)
