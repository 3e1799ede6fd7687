// Failure channels of tangled (see docs/DESIGN.md, "Errors"):
//  - bad user input (a file, an option, a code) throws tangled::Error with a one-line
//    message that names the input and the problem;
//  - a broken internal invariant aborts through TANGLED_CHECK, which stays on in
//    release builds;
//  - an algorithm's outcome (converged, budget exhausted, no rope found) is a field of
//    the result it returns, never an exception.
#pragma once

#include <stdexcept>
#include <string>

namespace tangled {

// Bad input from the user: a file that cannot be read, an invalid option, a malformed
// code. The message is one line and names what was wrong.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {
[[noreturn]] void CheckFailed(const char* expression, const char* file, int line,
                              const std::string& message);
}  // namespace internal

}  // namespace tangled

// Aborts with the expression, the place and the message when `condition` is false.
// For invariants of the code itself, never for user input.
#define TANGLED_CHECK(condition, message)                                                 \
  do {                                                                                    \
    if (!(condition)) ::tangled::internal::CheckFailed(#condition, __FILE__, __LINE__, \
                                                       (message));                        \
  } while (false)
