// Reading a rope polyline from CSV: one "x,y,z" row per point, meters, table frame,
// from end A to end B; an optional header line; blank lines and lines starting with '#'
// are skipped.
#pragma once

#include <filesystem>
#include <string>

#include "tangled/core/geometry.h"

namespace tangled::knot {

// Parses CSV text. `source` names the input in messages. Throws tangled::Error naming the
// line for a row that is not three numbers, a non-finite value, or fewer than 2 points.
Polyline3 ParsePolylineCsv(const std::string& text, const std::string& source);

// Reads and parses a file (throws tangled::Error if it cannot be read).
Polyline3 ReadPolylineCsv(const std::filesystem::path& path);

}  // namespace tangled::knot
