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
  if (!(options.arclength_window_lengths > 0) || !std::isfinite(options.arclength_window_lengths)) {
    std::ostringstream m;
    m << "GroundTruthOptions::arclength_window_lengths = " << options.arclength_window_lengths << "; must be > 0";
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
  const double d = perception.segments.rope_diameter_m;
  std::vector<double> s, t, inlier_s, inlier_t;
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const auto& seg = segments[i];
    s.clear();
    t.clear();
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
    std::vector<double> sorted = s;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median_s = sorted[sorted.size() / 2];
    // Direction from the points of this stretch of rope only: a segment at a crossing can
    // hold a few pixels of the other strand, whose arc lengths differ by tens of
    // centimetres and so dominated a plain covariance of position and arc length (2-3
    // flipped segments per scene). The stretch a segment covers spans about its length.
    const double window_m = options.arclength_window_lengths * std::max(seg.length_m, d);
    inlier_s.clear();
    inlier_t.clear();
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (std::abs(s[k] - median_s) > window_m) continue;
      inlier_s.push_back(s[k]);
      inlier_t.push_back(t[k]);
    }
    const double n = static_cast<double>(inlier_s.size());
    const double mean_s = std::accumulate(inlier_s.begin(), inlier_s.end(), 0.0) / n;
    const double mean_t = std::accumulate(inlier_t.begin(), inlier_t.end(), 0.0) / n;
    double cov = 0;
    for (std::size_t k = 0; k < inlier_s.size(); ++k) cov += (inlier_s[k] - mean_s) * (inlier_t[k] - mean_t);
    items.push_back({median_s, {i, cov < 0}});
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
