#pragma once

namespace tangled {
// The version of the library and the command line, "MAJOR.MINOR.PATCH".
const char* Version();
}  // namespace tangled
