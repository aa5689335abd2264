// SPDX-License-Identifier: MIT
// Mesh loading through assimp: OBJ with a URDF scale, COLLADA with Z_UP and Y_UP axes, errors.
#include "twincal/twin/mesh_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "twincal/kinematics/error.h"

namespace twincal::twin {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kTolerance = 1e-12;  // m

fs::path Dir() {
  const fs::path d = fs::path(TWINCAL_BINARY_DIR) / "tests/twin/meshes";
  fs::create_directories(d);
  return d;
}

// Bounding box of the vertices.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Box(const TriangleMesh& m) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return {lo, hi};
}

// A COLLADA file with one triangle (0,0,0), (1,0,0), (0,2,0) and the given up axis.
std::string Collada(const std::string& up_axis) {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>)" +
         up_axis + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos"><float_array id="tri-pos-array" count="9">0 0 0 1 0 0 0 2 0</float_array>
        <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="scene">
    <node id="n"><instance_geometry url="#tri"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

TEST(MeshLoaderTest, ObjWithUrdfScale) {
  const fs::path p = Dir() / "tetra.obj";
  std::ofstream(p) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const TriangleMesh m = LoadMesh(p.string(), Eigen::Vector3d(2.0, 3.0, 0.5));
  EXPECT_EQ(m.triangles.size(), 4u);
  const auto [lo, hi] = Box(m);
  EXPECT_LT((lo - Eigen::Vector3d::Zero()).norm(), kTolerance);
  EXPECT_LT((hi - Eigen::Vector3d(2.0, 3.0, 0.5)).norm(), kTolerance);
}

TEST(MeshLoaderTest, ColladaUpAxisIsMappedToZUp) {
  const fs::path z = Dir() / "tri_z.dae", y = Dir() / "tri_y.dae";
  std::ofstream(z) << Collada("Z_UP");
  std::ofstream(y) << Collada("Y_UP");
  // Z_UP: as written, the triangle lies in the xy plane, 2 m along y.
  const auto [zlo, zhi] = Box(LoadMesh(z.string(), Eigen::Vector3d::Ones()));
  EXPECT_LT((zhi - Eigen::Vector3d(1, 2, 0)).norm(), 1e-6);
  // Y_UP: the file's y is up, so its 2 m side becomes z.
  const auto [ylo, yhi] = Box(LoadMesh(y.string(), Eigen::Vector3d::Ones()));
  EXPECT_NEAR(yhi.z(), 2.0, 1e-6);
  EXPECT_NEAR(yhi.x(), 1.0, 1e-6);
  EXPECT_NEAR(ylo.y(), 0.0, 1e-6);
  EXPECT_NEAR(yhi.y(), 0.0, 1e-6);
}

TEST(MeshLoaderTest, UnreadableFileNamesThePath) {
  const fs::path p = Dir() / "broken.stl";
  std::ofstream(p) << "this is not a mesh";
  try {
    LoadMesh(p.string(), Eigen::Vector3d::Ones());
    FAIL();
  } catch (const kinematics::ModelError& e) {
    EXPECT_THAT(e.what(), HasSubstr("broken.stl"));
  }
}

}  // namespace
}  // namespace twincal::twin
