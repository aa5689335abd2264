// SPDX-License-Identifier: MIT
#include "twincal/twin/mesh_loader.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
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

void Collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
             const Eigen::Matrix3d& R_up, const Eigen::Vector3d& scale, TriangleMesh* out) {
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
  for (unsigned c = 0; c < node->mNumChildren; ++c) {
    Collect(scene, node->mChildren[c], X, R_up, scale, out);
  }
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw kinematics::ModelError(
        path, 0, "mesh", std::string("assimp cannot read it: ") + importer.GetErrorString());
  }
  const bool collada = Lower(path).ends_with(".dae");
  const Eigen::Matrix3d R_up = collada ? ColladaUpRotation(path) : Eigen::Matrix3d::Identity();
  TriangleMesh out;
  Collect(scene, scene->mRootNode, aiMatrix4x4(), R_up, scale, &out);
  if (out.triangles.empty()) {
    throw kinematics::ModelError(path, 0, "mesh", "no triangles in the file");
  }
  return out;
}

}  // namespace twincal::twin
