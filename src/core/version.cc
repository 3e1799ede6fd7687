#include "tangled/core/version.h"

namespace tangled {
const char* Version() { return TANGLED_VERSION; }
}  // namespace tangled
