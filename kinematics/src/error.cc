// SPDX-License-Identifier: MIT
#include "twincal/kinematics/error.h"

#include <sstream>
#include <utility>

namespace twincal::kinematics {
namespace {

std::string Format(const std::string& source, int line, const std::string& element,
                   const std::string& message) {
  std::ostringstream out;
  if (!source.empty()) {
    out << source;
    if (line > 0) out << ':' << line;
    out << ": ";
  }
  if (!element.empty()) out << element << ": ";
  out << message;
  return out.str();
}

}  // namespace

ModelError::ModelError(std::string source, int line, std::string element, std::string message)
    : std::runtime_error(Format(source, line, element, message)),
      source_(std::move(source)),
      line_(line),
      element_(std::move(element)),
      message_(std::move(message)) {}

}  // namespace twincal::kinematics
