# SPDX-License-Identifier: MIT
twincal_add_library(kinematics
  SOURCES
    src/error.cc
    src/check.cc
    src/pose.cc
    src/so3.cc
    src/robot_model.cc
    src/urdf_io.cc
    src/urdf_checker.cc
    src/urdf_export.cc
    src/dh_yaml.cc
    src/mesh_uri.cc
    src/yaml_reader.cc
    src/dh_bounds.cc
    src/atomic_file.cc
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp::yaml-cpp
  PRIVATE_DEPS urdfdom::urdfdom_model PkgConfig::TINYXML)
