#include "tangled/learning/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "tangled/core/error.h"

namespace tangled::learning {

PixelArcLengths ParseRopePixels(const nlohmann::json& truth, const std::string& name) {
  if (!truth.is_object() || !truth.contains("rope_pixels") || !truth["rope_pixels"].is_array())
    throw Error(name + ": no \"rope_pixels\" array");
  PixelArcLengths pixels;
  pixels.reserve(truth["rope_pixels"].size());
  for (const auto& e : truth["rope_pixels"]) {
    if (!e.is_array() || e.size() != 2 || !e[0].is_number_integer() || !e[1].is_number())
      throw Error(name + ": a \"rope_pixels\" entry is not [pixel_index, arclength_m]");
    const long long index = e[0].get<long long>();
    const double s = e[1].get<double>();
    if (index < 0 || index > (1LL << 31) - 1 || !std::isfinite(s) || s < 0)
      throw Error(name + ": \"rope_pixels\" entry [" + std::to_string(index) + ", " + std::to_string(s) +
                  "] out of range");
    pixels[static_cast<int>(index)] = s;
  }
  return pixels;
}

void Validate(const GroundTruthOptions& options) {
  if (!(options.min_rope_fraction > 0 && options.min_rope_fraction <= 1)) {
    std::ostringstream m;
    m << "GroundTruthOptions::min_rope_fraction = " << options.min_rope_fraction << "; must be in (0, 1]";
    throw Error(m.str());
  }
}

std::vector<int> GroundTruthOrdering::Ids() const {
  std::vector<int> ids;
  ids.reserve(ordering.size());
  for (const auto& s : ordering) ids.push_back(s.segment);
  return ids;
}

GroundTruthOrdering TrueOrdering(const perception::PerceptionResult& perception, const PixelArcLengths& pixels,
                                 const GroundTruthOptions& options) {
  Validate(options);
  GroundTruthOrdering out;
  struct Item {
    double s;
    inference::OrderedSegment seg;
  };
  std::vector<Item> items;
  const auto& segments = perception.segments.segments;
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const auto& seg = segments[i];
    std::vector<double> s, t;
    for (int k : seg.point_indices) {
      TANGLED_CHECK(k >= 0 && k < static_cast<int>(perception.rope_cloud_index.size()),
                    "segment point index outside the rope points");
      const auto it = pixels.find(perception.rope_cloud_index[k]);
      if (it == pixels.end()) continue;
      s.push_back(it->second);
      t.push_back((perception.rope_points_W[k] - seg.a_W).head<2>().dot(seg.direction_W.head<2>()));
    }
    if (s.empty() || static_cast<double>(s.size()) < options.min_rope_fraction * seg.point_indices.size()) {
      out.not_rope.push_back(i);
      continue;
    }
    const double mean_s = std::accumulate(s.begin(), s.end(), 0.0) / s.size();
    const double mean_t = std::accumulate(t.begin(), t.end(), 0.0) / t.size();
    double cov = 0;
    for (std::size_t k = 0; k < s.size(); ++k) cov += (s[k] - mean_s) * (t[k] - mean_t);
    std::vector<double> sorted = s;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    items.push_back({sorted[sorted.size() / 2], {i, cov < 0}});
  }
  // Ties (two pieces of one cross-section) keep segment order, so y is deterministic.
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.s < b.s; });
  for (const auto& item : items) {
    out.ordering.push_back(item.seg);
    out.arclength_m.push_back(item.s);
  }
  return out;
}

}  // namespace tangled::learning
