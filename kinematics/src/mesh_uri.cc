// SPDX-License-Identifier: MIT
// ROS-style resolution of package:// and file:// mesh URIs.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace fs = std::filesystem;
namespace {

// True if `dir` holds a package.xml whose <name> is `name`.
bool DeclaresPackage(const fs::path& dir, const std::string& name) {
  std::ifstream in(dir / "package.xml");
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str().find("<name>" + name + "</name>") != std::string::npos;
}

std::string IfExists(const fs::path& p) {
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return fs::absolute(p, ec).lexically_normal().string();
  return {};
}

}  // namespace

std::vector<std::string> EffectivePackagePath(const std::vector<std::string>& package_path) {
  std::vector<std::string> dirs = package_path;
  if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':')) {
      if (!item.empty()) dirs.push_back(item);
    }
  }
  return dirs;
}

std::string ResolveMeshUri(const std::string& uri, const std::string& base_dir,
                           const std::vector<std::string>& package_path) {
  static const std::string kPackage = "package://";
  static const std::string kFile = "file://";
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest_all = uri.substr(kPackage.size());
    const size_t slash = rest_all.find('/');
    if (slash == std::string::npos) return {};
    const std::string name = rest_all.substr(0, slash);
    const std::string rest = rest_all.substr(slash + 1);
    for (const std::string& dir : EffectivePackagePath(package_path)) {
      // DIR/NAME/rest, or DIR itself when it is the package (its package.xml names it).
      if (std::string p = IfExists(fs::path(dir) / name / rest); !p.empty()) return p;
      if (DeclaresPackage(dir, name)) {
        if (std::string p = IfExists(fs::path(dir) / rest); !p.empty()) return p;
      }
    }
    if (!base_dir.empty()) {
      std::error_code ec;
      fs::path dir = fs::absolute(base_dir, ec).lexically_normal();
      while (!dir.empty()) {
        if (dir.filename() == name || DeclaresPackage(dir, name)) {
          if (std::string p = IfExists(dir / rest); !p.empty()) return p;
        }
        if (dir == dir.parent_path()) break;
        dir = dir.parent_path();
      }
    }
    return {};
  }
  std::string path = uri;
  if (uri.rfind(kFile, 0) == 0) path = uri.substr(kFile.size());
  fs::path p(path);
  if (p.is_relative() && !base_dir.empty()) p = fs::path(base_dir) / p;
  return IfExists(p);
}

}  // namespace twincal::kinematics
