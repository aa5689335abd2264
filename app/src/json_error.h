// SPDX-License-Identifier: MIT
// The message of an nlohmann::json exception without its "[json.exception.NAME.ID] " prefix,
// for errors that name the user's file and line instead (the bad-input policy: no raw
// exception text).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace twincal::app {

inline std::string JsonErrorText(const nlohmann::json::exception& e) {
  std::string s = e.what();
  if (s.rfind("[json.exception.", 0) == 0) {
    const auto end = s.find("] ");
    if (end != std::string::npos) s.erase(0, end + 2);
  }
  return s;
}

}  // namespace twincal::app
