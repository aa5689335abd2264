// SPDX-License-Identifier: MIT
#include "q_parse.h"

#include <cmath>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "twincal/kinematics/error.h"

namespace twincal::app {

std::vector<std::string> SplitPath(const std::string& colon_separated) {
  std::vector<std::string> out;
  std::stringstream ss(colon_separated);
  std::string item;
  while (std::getline(ss, item, ':')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

Eigen::VectorXd ParseConfiguration(const std::string& text, const kinematics::RobotModel& model,
                                   const std::string& source, int line) {
  std::string s = text;
  for (char& c : s) {
    if (c == ',') c = ' ';
  }
  std::istringstream is(s);
  std::vector<double> values;
  std::string token;
  while (is >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw kinematics::ModelError(source, line, "",
                                   "expected a joint value in rad or m, got \"" + token + "\"");
    }
    values.push_back(v);
  }
  if (static_cast<int>(values.size()) != model.num_joints()) {
    throw kinematics::ModelError(source, line, "",
                                 "expected " + std::to_string(model.num_joints()) +
                                     " joint values for robot '" + model.name() + "', got " +
                                     std::to_string(values.size()));
  }
  Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(values.data(), values.size());
  if (const std::string err = model.CheckLimits(q); !err.empty()) {
    throw kinematics::ModelError(source, line, "", err);
  }
  return q;
}

int ForEachConfiguration(const std::string& arg, const kinematics::RobotModel& model,
                         const std::string& flag,
                         const std::function<void(const Eigen::VectorXd&)>& fn) {
  if (arg != "-") {
    fn(ParseConfiguration(arg, model, flag, 0));
    return kExitOk;
  }
  std::string line;
  int number = 0;
  while (std::getline(std::cin, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    fn(ParseConfiguration(line, model, "<stdin>", number));
    std::cout.flush();
  }
  return kExitOk;
}

}  // namespace twincal::app
