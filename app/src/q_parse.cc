// SPDX-License-Identifier: MIT
#include "q_parse.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "json_error.h"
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

namespace {

// A line of either form (see ForEachConfiguration).
Eigen::VectorXd ParseLine(const std::string& line, const kinematics::RobotModel& model,
                          const std::string& source, int number) {
  const auto first = line.find_first_not_of(" \t\r");
  if (line[first] != '{') return ParseConfiguration(line, model, source, number);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {  // parse_error, out_of_range (1e400)
    throw kinematics::ModelError(source, number, "", "not JSON: " + JsonErrorText(e));
  }
  if (!j.is_object() || !j.contains("q") || !j["q"].is_array())
    throw kinematics::ModelError(source, number, "q", "expected an object with a list \"q\"");
  std::string text;
  for (const auto& v : j["q"]) {
    if (!v.is_number()) throw kinematics::ModelError(source, number, "q", "expected numbers");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g ", v.get<double>());
    text += buf;
  }
  return ParseConfiguration(text, model, source, number);
}

}  // namespace

void ReadConfigurations(const std::string& path, const kinematics::RobotModel& model,
                        std::vector<Eigen::VectorXd>* out) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument(path + ": cannot read");
  std::string line;
  int number = 0;
  while (std::getline(f, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    out->push_back(ParseLine(line, model, path, number));
  }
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
    fn(ParseLine(line, model, "<stdin>", number));
    std::cout.flush();
  }
  return kExitOk;
}

}  // namespace twincal::app
