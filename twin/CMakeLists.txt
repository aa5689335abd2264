# SPDX-License-Identifier: MIT
twincal_add_library(twin
  SOURCES src/twin_options.cc src/options_yaml.cc src/mesh_loader.cc src/collision_shapes.cc
          src/link_layout.cc src/multibody_builder.cc src/safety_checker.cc src/perturbation.cc src/twin.cc
  PUBLIC_DEPS twincal::kinematics Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::BULLET assimp::assimp yaml-cpp::yaml-cpp)
