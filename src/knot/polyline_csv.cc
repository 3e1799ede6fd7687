#include "tangled/knot/polyline_csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"

namespace tangled::knot {

namespace {

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

// Parses a whole field as a double; false if it is not a number.
bool ParseNumber(const std::string& field, double* value) {
  const std::string f = Trim(field);
  if (f.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(f.c_str(), &end);
  return end == f.c_str() + f.size();
}

}  // namespace

Polyline3 ParsePolylineCsv(const std::string& text, const std::string& source) {
  Polyline3 rope;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool first_content = true;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(t);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    if (!t.empty() && t.back() == ',') fields.push_back("");
    double v[3];
    bool numeric = fields.size() == 3;
    for (std::size_t k = 0; numeric && k < 3; ++k) numeric = ParseNumber(fields[k], &v[k]);
    if (!numeric) {
      if (first_content) {  // a header line
        first_content = false;
        continue;
      }
      throw Error(source + " line " + std::to_string(line_no) +
                  ": expected three comma-separated numbers x,y,z (meters), got '" +
                  (t.size() > 60 ? t.substr(0, 57) + "..." : t) + "'");
    }
    first_content = false;
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(v[k])) {
        throw Error(source + " line " + std::to_string(line_no) + ": non-finite value '" +
                    Trim(fields[k]) + "'");
      }
    }
    rope.push_back(Vec3(v[0], v[1], v[2]));
  }
  if (rope.size() < 2) {
    throw Error(source + ": " + std::to_string(rope.size()) +
                " point(s); a rope polyline needs at least 2");
  }
  return rope;
}

Polyline3 ReadPolylineCsv(const std::filesystem::path& path) {
  return ParsePolylineCsv(ReadFile(path), path.string());
}

}  // namespace tangled::knot
