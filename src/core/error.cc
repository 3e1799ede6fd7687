#include "tangled/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace tangled::internal {

void CheckFailed(const char* expression, const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "tangled: internal error: %s:%d: check '%s' failed: %s\n", file, line,
               expression, message.c_str());
  std::abort();
}

}  // namespace tangled::internal
