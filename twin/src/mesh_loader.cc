// SPDX-License-Identifier: MIT
#include "twincal/twin/mesh_loader.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "twincal/kinematics/error.h"

namespace twincal::twin {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

/// Rotation taking a COLLADA file's up axis to z (identity unless it declares Y_UP or X_UP).
Eigen::Matrix3d ColladaUpRotation(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const size_t tag = text.find("<up_axis>");
  if (tag == std::string::npos) return Eigen::Matrix3d::Identity();
  const std::string axis = text.substr(tag + 9, 4);
  if (axis == "Y_UP") return Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).matrix();
  if (axis == "X_UP") return Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).matrix();
  return Eigen::Matrix3d::Identity();
}

// Every mesh of the scene with node transforms applied. Iterative (explicit stack): a deep
// node tree in the file cannot overflow the call stack.
void Collect(const aiScene* scene, const Eigen::Matrix3d& R_up, const Eigen::Vector3d& scale,
             TriangleMesh* out) {
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack = {{scene->mRootNode, aiMatrix4x4()}};
  while (!stack.empty()) {
    const auto [node, parent] = stack.back();
    stack.pop_back();
    const aiMatrix4x4 X = parent * node->mTransformation;
    for (unsigned m = 0; m < node->mNumMeshes; ++m) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
      const int first = static_cast<int>(out->vertices.size());
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = X * mesh->mVertices[v];
        out->vertices.push_back((R_up * Eigen::Vector3d(p.x, p.y, p.z)).cwiseProduct(scale));
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        out->triangles.emplace_back(first + static_cast<int>(face.mIndices[0]),
                                    first + static_cast<int>(face.mIndices[1]),
                                    first + static_cast<int>(face.mIndices[2]));
      }
    }
    for (unsigned c = node->mNumChildren; c-- > 0;) stack.emplace_back(node->mChildren[c], X);
  }
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, const Eigen::Vector3d& scale) {
  std::error_code ec;
  const auto file_bytes = std::filesystem::file_size(path, ec);
  if (!ec && file_bytes > kMaxMeshFileBytes) {
    throw kinematics::ModelError(path, 0, "mesh",
                                 "file of " + std::to_string(file_bytes) + " bytes, more than the " +
                                     std::to_string(kMaxMeshFileBytes) +
                                     " a collision mesh may have; decimate it");
  }
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Read first, count, then post-process: the slow steps (joining identical vertices) never
  // run on a mesh past the cap.
  const aiScene* scene = importer.ReadFile(path, 0);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw kinematics::ModelError(
        path, 0, "mesh", std::string("assimp cannot read it: ") + importer.GetErrorString());
  }
  std::size_t faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) faces += scene->mMeshes[m]->mNumFaces;
  if (faces > kMaxMeshTriangles) {
    throw kinematics::ModelError(path, 0, "mesh",
                                 std::to_string(faces) + " faces, more than the " +
                                     std::to_string(kMaxMeshTriangles) +
                                     " a collision mesh may have; decimate it");
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                       aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw kinematics::ModelError(
        path, 0, "mesh", std::string("assimp cannot process it: ") + importer.GetErrorString());
  }
  const bool collada = Lower(path).ends_with(".dae");
  const Eigen::Matrix3d R_up = collada ? ColladaUpRotation(path) : Eigen::Matrix3d::Identity();
  TriangleMesh out;
  Collect(scene, R_up, scale, &out);
  if (out.triangles.empty()) {
    throw kinematics::ModelError(path, 0, "mesh", "no triangles in the file");
  }
  for (const Eigen::Vector3d& v : out.vertices) {
    if (!v.allFinite() || v.cwiseAbs().maxCoeff() > kMaxMeshCoordinate) {
      throw kinematics::ModelError(path, 0, "mesh",
                                   "a vertex (after scale) is not finite or farther than 1e4 m "
                                   "from the origin");
    }
  }
  return out;
}

}  // namespace twincal::twin
