// SPDX-License-Identifier: MIT
#include "q_parse.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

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

namespace {

// Lines of standard input read straight from file descriptor 0, so that whether more input is
// already waiting can be asked (std::cin's buffer cannot say so).
class StdinLines {
 public:
  // The next line (without its newline) into *line; false at the end of input.
  bool Next(std::string* line) {
    for (;;) {
      const size_t nl = buffer_.find('\n', start_);
      if (nl != std::string::npos) {
        line->assign(buffer_, start_, nl - start_);
        start_ = nl + 1;
        return true;
      }
      if (eof_) {
        if (start_ >= buffer_.size()) return false;
        line->assign(buffer_, start_, std::string::npos);
        start_ = buffer_.size();
        return true;
      }
      Fill();
    }
  }

  // True when a next line (or the end of input) is available without waiting.
  bool Ready() const {
    if (eof_ || buffer_.find('\n', start_) != std::string::npos) return true;
    pollfd p{STDIN_FILENO, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;
  }

 private:
  void Fill() {
    if (start_ > 0) {
      buffer_.erase(0, start_);
      start_ = 0;
    }
    char chunk[65536];
    for (;;) {
      const ssize_t got = ::read(STDIN_FILENO, chunk, sizeof chunk);
      if (got > 0) {
        buffer_.append(chunk, static_cast<size_t>(got));
        return;
      }
      if (got < 0 && errno == EINTR) continue;
      eof_ = true;  // the end, or an unreadable input: either way no more lines
      return;
    }
  }

  std::string buffer_;
  size_t start_ = 0;
  bool eof_ = false;
};

}  // namespace

int ForEachConfigurationBatch(
    const std::string& arg, const kinematics::RobotModel& model, const std::string& flag,
    int max_batch, const std::function<void(const std::vector<Eigen::VectorXd>&)>& fn) {
  if (max_batch < 1)
    throw std::logic_error("ForEachConfigurationBatch: max_batch must be >= 1");
  if (arg != "-") {
    fn({ParseConfiguration(arg, model, flag, 0)});
    return kExitOk;
  }
  std::vector<Eigen::VectorXd> batch;
  const auto hand_over = [&] {
    if (batch.empty()) return;
    fn(batch);
    std::cout.flush();
    batch.clear();
  };
  StdinLines in;
  std::string line;
  int number = 0;
  while (in.Next(&line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos && line[first] != '#') {
      try {
        batch.push_back(ParseLine(line, model, "<stdin>", number));
      } catch (...) {
        hand_over();  // the answers for the lines before the bad one stand
        throw;
      }
    }
    if (static_cast<int>(batch.size()) >= max_batch || !in.Ready()) hand_over();
  }
  hand_over();
  return kExitOk;
}

int ForEachConfiguration(const std::string& arg, const kinematics::RobotModel& model,
                         const std::string& flag,
                         const std::function<void(const Eigen::VectorXd&)>& fn) {
  return ForEachConfigurationBatch(arg, model, flag, 1,
                                   [&](const std::vector<Eigen::VectorXd>& qs) { fn(qs[0]); });
}

}  // namespace twincal::app
