// SPDX-License-Identifier: MIT
// Internal invariant checks: the third of the project's three error tiers.
//
//   1. Bad input from a file, a flag or a caller's data: an exception naming the file, line
//      or field and what was expected (std::invalid_argument, kinematics::ModelError, ...);
//      the CLI prints it and exits 2 ("bad input").
//   2. A failure at run time that the input did not cause (a file cannot be written, the
//      twin does not settle, memory runs out): std::runtime_error and friends; exit 1.
//   3. A broken internal invariant or an API used against its contract by our own code (a
//      bug): TWINCAL_CHECK(condition, values...) throws kinematics::InternalError whose
//      message names the condition, file:line and the values; the CLI prints it and exits 70
//      (EX_SOFTWARE), so that a bug is never reported as bad input. It throws rather than
//      aborts so that the Python module and tests see an exception, not a dead process.
//
// TWINCAL_CHECK is always on (release builds too). Its values are evaluated whether or not
// the condition holds: pass variables or cheap expressions. Example:
//   TWINCAL_CHECK(J.rows() == 6, J.rows(), J.cols());
//   -> InternalError("internal error: jacobian.cc:42: TWINCAL_CHECK(J.rows() == 6) failed
//      with J.rows() = 3, J.cols() = 7 (a bug in twincal: please report it)")
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace twincal::kinematics {

/// Exit code of the CLI for an InternalError (EX_SOFTWARE of sysexits.h).
inline constexpr int kExitInternalError = 70;

/// A failed TWINCAL_CHECK. Not a std::invalid_argument: a bug is not bad input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace check_internal {

/// Throws InternalError with the message (expressions: the macro's arguments as written,
/// "cond, a, b"; values: each value preceded by '\x1f').
[[noreturn]] void Fail(const char* file, int line, const char* expressions,
                       const std::string& values);

inline void Append(std::ostringstream&) {}
template <typename T, typename... Rest>
void Append(std::ostringstream& os, const T& value, const Rest&... rest) {
  os << '\x1f' << value;  // unit separator between values; Fail pairs them with their names
  Append(os, rest...);
}

template <typename... Values>
bool Holds(bool condition, const Values&...) {
  return condition;
}

template <typename... Values>
[[noreturn]] void Failed(const char* file, int line, const char* expressions, bool,
                         const Values&... values) {
  std::ostringstream os;
  Append(os, values...);
  Fail(file, line, expressions, os.str());
}

}  // namespace check_internal
}  // namespace twincal::kinematics

/// TWINCAL_CHECK(condition, values...): see the file comment.
#define TWINCAL_CHECK(...)                                                            \
  do {                                                                                \
    if (!::twincal::kinematics::check_internal::Holds(__VA_ARGS__))                   \
      ::twincal::kinematics::check_internal::Failed(__FILE__, __LINE__, #__VA_ARGS__, \
                                                    __VA_ARGS__);                     \
  } while (false)
