# SPDX-License-Identifier: MIT
twincal_add_test(calib_kernel_test SOURCES kernel_test.cc LIBS twincal::calib LABELS calib)
twincal_add_test(calib_gaussian_process_test SOURCES gaussian_process_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_hyperparameter_fit_test SOURCES hyperparameter_fit_test.cc
                 LIBS twincal::calib LABELS calib)
twincal_add_test(calib_inducing_gp_test SOURCES inducing_gp_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_pivoted_cholesky_test SOURCES pivoted_cholesky_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_dense_cholesky_test SOURCES dense_cholesky_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_prediction_cache_test SOURCES prediction_cache_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_pool_posterior_test SOURCES pool_posterior_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_integrated_variance_test SOURCES integrated_variance_test.cc
                 LIBS twincal::calib LABELS calib)
twincal_add_test(calib_candidate_refinement_test SOURCES candidate_refinement_test.cc
                 LIBS twincal::calib LABELS calib)
twincal_add_test(calib_calibrator_test SOURCES calibrator_test.cc LIBS twincal::calib LABELS calib)
target_include_directories(calib_calibrator_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_parametric_calibration_test SOURCES parametric_calibration_test.cc
                 LIBS twincal::calib LABELS calib)
target_include_directories(calib_parametric_calibration_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_identifiability_test SOURCES identifiability_test.cc LIBS twincal::calib
                 LABELS calib)
target_include_directories(calib_identifiability_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_measurement_csv_test SOURCES measurement_csv_test.cc LIBS twincal::calib
                 LABELS calib)
twincal_add_test(calib_physical_model_test SOURCES physical_model_test.cc LIBS twincal::calib
                 LABELS calib)
target_include_directories(calib_physical_model_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
# The twin stands in for the real arm here: the test links both halves (the libraries do not).
twincal_add_test(calib_physical_recovery_test SOURCES physical_recovery_test.cc
                 LIBS twincal::calib twincal::twin LABELS calib TIMEOUT 600)
target_include_directories(calib_physical_recovery_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_batched_prediction_test SOURCES batched_prediction_test.cc
                 LIBS twincal::calib LABELS calib)
target_include_directories(calib_batched_prediction_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_active_session_test SOURCES active_session_test.cc LIBS twincal::calib
                 LABELS calib)
target_include_directories(calib_active_session_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_parametric_posterior_test SOURCES parametric_posterior_test.cc
                 LIBS twincal::calib LABELS calib)
target_include_directories(calib_parametric_posterior_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_measurement_residual_test SOURCES measurement_residual_test.cc
                 LIBS twincal::calib LABELS calib)
target_include_directories(calib_measurement_residual_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_options_test SOURCES options_test.cc LIBS twincal::calib LABELS calib)
target_include_directories(calib_options_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_parameter_bounds_test SOURCES parameter_bounds_test.cc LIBS twincal::calib
                 LABELS calib)
target_include_directories(calib_parameter_bounds_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
twincal_add_test(calib_model_file_test SOURCES model_file_test.cc LIBS twincal::calib LABELS calib)
target_include_directories(calib_model_file_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
