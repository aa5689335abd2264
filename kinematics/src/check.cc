// SPDX-License-Identifier: MIT
#include "twincal/kinematics/check.h"

#include <vector>

namespace twincal::kinematics::check_internal {
namespace {

// The macro's arguments as written, split at top-level commas ("f(a, b) == 1, x" -> 2).
std::vector<std::string> SplitArguments(const std::string& s) {
  std::vector<std::string> out(1);
  int depth = 0;
  bool quoted = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '"' && (i == 0 || s[i - 1] != '\\')) quoted = !quoted;
    if (!quoted) {
      if (c == '(' || c == '[' || c == '{') ++depth;
      if (c == ')' || c == ']' || c == '}') --depth;
      if (c == ',' && depth <= 0) {
        out.emplace_back();
        continue;
      }
    }
    if (!(out.back().empty() && c == ' ')) out.back() += c;
  }
  return out;
}

}  // namespace

void Fail(const char* file, int line, const char* expressions, const std::string& values) {
  const std::vector<std::string> names = SplitArguments(expressions);
  std::vector<std::string> printed;
  size_t start = 0;
  while (start < values.size()) {  // every value starts with the separator
    const size_t next = values.find('\x1f', start + 1);
    printed.push_back(
        values.substr(start + 1, next == std::string::npos ? std::string::npos : next - start - 1));
    start = next == std::string::npos ? values.size() : next;
  }
  std::string base = file;
  const size_t slash = base.find_last_of('/');
  if (slash != std::string::npos) base = base.substr(slash + 1);
  std::string message = "internal error: " + base + ":" + std::to_string(line) +
                        ": TWINCAL_CHECK(" + names.front() + ") failed";
  for (size_t i = 0; i < printed.size(); ++i) {
    // Names and values pair up unless a template argument list confused the split.
    const std::string name = names.size() == printed.size() + 1 ? names[i + 1] : "value";
    message += (i == 0 ? " with " : ", ") + name + " = " + printed[i];
  }
  message += " (a bug in twincal: please report it)";
  throw InternalError(message);
}

}  // namespace twincal::kinematics::check_internal
