// SPDX-License-Identifier: MIT
// Typed exceptions for bad input from files or users (tier 1 of twincal's error policy).
#pragma once

#include <stdexcept>
#include <string>

namespace twincal::kinematics {

/// Bad input in a robot description (URDF, DH YAML) or a user-given value.
/// what() reads "SOURCE:LINE: ELEMENT: message" with the parts that are known, for instance
/// "wam7.urdf:41: link 'wam_link3': expected a non-negative mass in kg, got -1".
class ModelError : public std::runtime_error {
 public:
  /// \param[in] source File name, or "<string>" for in-memory input; may be empty.
  /// \param[in] line 1-based line number, or 0 when unknown.
  /// \param[in] element What the error is about ("joint 'j3'", "joints[2].alpha"); may be empty.
  /// \param[in] message What was expected and what was found.
  ModelError(std::string source, int line, std::string element, std::string message);

  const std::string& source() const { return source_; }
  int line() const { return line_; }
  const std::string& element() const { return element_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_;
  int line_;
  std::string element_;
  std::string message_;
};

}  // namespace twincal::kinematics
