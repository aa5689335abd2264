// SPDX-License-Identifier: MIT
// Triangle meshes for colliders, read with assimp (STL, OBJ, DAE and what else it reads).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace twincal::twin {

/// Vertices (m, mesh frame after `scale`) and triangles (vertex indices).
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Loads every mesh of the file's scene with node transforms applied, multiplied
/// component-wise by `scale` (URDF <mesh scale>). COLLADA files keep the coordinates of
/// their <up_axis> convention mapped to z-up: a Y_UP file is rotated by +90 deg about x
/// (y becomes z), X_UP by -90 deg about y, Z_UP is used as written (assimp's own Y-up
/// conversion is switched off). Throws kinematics::ModelError naming `path` and assimp's
/// message when the file cannot be read or holds no triangles.
TriangleMesh LoadMesh(const std::string& path, const Eigen::Vector3d& scale);

}  // namespace twincal::twin
