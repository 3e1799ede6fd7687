// Shared by the sim tests: whether this build runs under AddressSanitizer (3-5x slower),
// where the statistical tests shrink their samples.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define TANGLED_SIM_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TANGLED_SIM_UNDER_ASAN 1
#endif
#endif
#ifndef TANGLED_SIM_UNDER_ASAN
#define TANGLED_SIM_UNDER_ASAN 0
#endif

namespace tangled::sim::testing {
constexpr bool kUnderAsan = TANGLED_SIM_UNDER_ASAN != 0;
}  // namespace tangled::sim::testing
