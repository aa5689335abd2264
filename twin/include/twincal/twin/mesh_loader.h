// SPDX-License-Identifier: MIT
// Triangle meshes for colliders, read with assimp (STL, OBJ, DAE and what else it reads).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace twincal::twin {

/// Caps on a collision mesh (documented in docs/robot_formats.md): a serial arm's link needs
/// thousands of triangles, not millions; past these LoadMesh refuses the file before the
/// slow steps of the import and of Bullet's collision shapes.
inline constexpr std::size_t kMaxMeshTriangles = 200000;
inline constexpr std::uintmax_t kMaxMeshFileBytes = std::uintmax_t{256} << 20;  // 256 MiB
inline constexpr double kMaxMeshCoordinate = 1e4;  ///< m, |vertex coordinate| after scale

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
/// message when the file cannot be read or holds no triangles, and when it is past a cap
/// above (triangles, bytes, coordinates).
TriangleMesh LoadMesh(const std::string& path, const Eigen::Vector3d& scale);

}  // namespace twincal::twin
