#include "tangled/inference/infer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "tangled/core/error.h"

namespace tangled::inference {

void Validate(const CrossingJudgementOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw Error("CrossingJudgementOptions::" + field + " = " + std::to_string(value) + "; must be " + rule);
  };
  if (!(o.near_diameters >= 0)) fail("near_diameters", o.near_diameters, ">= 0");
  if (!(o.far_diameters > o.near_diameters)) fail("far_diameters", o.far_diameters, "> near_diameters");
  if (!(o.lateral_diameters > 0)) fail("lateral_diameters", o.lateral_diameters, "> 0");
  if (!(o.other_exclusion_diameters >= 0)) fail("other_exclusion_diameters", o.other_exclusion_diameters, ">= 0");
  if (!(o.height_quantile >= 0 && o.height_quantile <= 1)) fail("height_quantile", o.height_quantile, "in [0, 1]");
  if (o.min_points < 1) fail("min_points", o.min_points, ">= 1");
  if (!(o.top_radius_diameters >= 0 && o.top_radius_diameters <= 3))
    fail("top_radius_diameters", o.top_radius_diameters, "in [0, 3]");
  if (!(o.top_quantile >= 0 && o.top_quantile <= 1)) fail("top_quantile", o.top_quantile, "in [0, 1]");
  if (o.top_min_votes < 1) fail("top_min_votes", o.top_min_votes, ">= 1");
  if (!(o.top_ambiguity_diameters >= 0)) fail("top_ambiguity_diameters", o.top_ambiguity_diameters, ">= 0");
  if (!(o.top_vote_share > 0.5 && o.top_vote_share <= 1)) fail("top_vote_share", o.top_vote_share, "in (0.5, 1]");
}

Polyline3 RopePolyline(const perception::SegmentSet& segments, const Ordering& ordering) {
  Polyline3 rope;
  if (ordering.empty()) return rope;
  auto entry = [&](const OrderedSegment& s) {
    const auto& seg = segments.segments[s.segment];
    return s.reversed ? seg.b_W : seg.a_W;
  };
  auto exit = [&](const OrderedSegment& s) {
    const auto& seg = segments.segments[s.segment];
    return s.reversed ? seg.a_W : seg.b_W;
  };
  rope.push_back(entry(ordering.front()));
  for (const auto& s : ordering) rope.push_back(segments.segments[s.segment].center_W);
  rope.push_back(exit(ordering.back()));
  return rope;
}

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double Quantile(std::vector<double> v, double q) {
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The polyline piece (index i: from vertex i to i+1) through `p` whose arc-length range is
// closest to `s`, and the parameter of `p` along it.
bool LocateOnPolyline(const Polyline3& rope, const std::vector<double>& arc, const Vec2& p, double s, int* piece,
                      double* t) {
  double best = 1e300;
  for (int i = 0; i + 1 < static_cast<int>(rope.size()); ++i) {
    const Vec2 a = rope[i].head<2>(), b = rope[i + 1].head<2>();
    const Vec2 ab = b - a;
    const double len2 = ab.squaredNorm();
    if (len2 < 1e-18) continue;
    const double u = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
    // The crossing lies on the piece up to the knot module's sub-micrometre perturbation.
    if ((a + u * ab - p).norm() > 1e-5) continue;
    const double si = arc[i] + u * (arc[i + 1] - arc[i]);
    if (std::abs(si - s) < best) {
      best = std::abs(si - s);
      *piece = i;
      *t = u;
    }
  }
  return best < 1e299;
}

}  // namespace

knot::RopeKnotSummary AnalyzeInferredRope(const Polyline3& rope_W, int max_crossings) {
  if (rope_W.size() < 2) return knot::AnalyzeRope(rope_W);
  const auto crossings = knot::FindRopeCrossings(rope_W);
  if (static_cast<int>(crossings.size()) <= max_crossings) return knot::AnalyzeRope(rope_W);
  // The knot type and the plan search over Reidemeister moves grow fast with the crossing
  // count (minutes at ~1000); so many crossings only come from a wrong ordering (long
  // jumps across the rope). The diagram is still reported; what needs the search is not.
  knot::RopeKnotSummary summary;
  summary.crossings = crossings;
  const knot::GaussCode code = knot::RopeGaussCode(rope_W);
  summary.gauss_code = knot::ToString(code);
  summary.graph = knot::BuildIntersectionGraph(rope_W, summary.crossings);
  summary.knot = summary.knot_from_b = "unknown";
  summary.untangled_paper = knot::OverUnderChanges(code) <= 1;
  summary.untangled_rigorous = knot::Verdict::kUndecided;
  summary.optimal_moves = -1;
  return summary;
}

namespace {

// Which ordered segment holds each rope point, and the arc length (along the rope
// polyline, before any lift) of each ordered segment's centre: what the vote at a
// crossing needs (CrossingJudgementOptions::top_radius_diameters).
struct SegmentArcs {
  std::vector<int> position_of_point;  // index into the ordering, -1: no ordered segment
  std::vector<double> centre_arc_m;    // per ordering position
  std::vector<double> half_length_m;   // per ordering position
};

knot::RopeKnotSummary Judge(Polyline3* rope_W, const std::vector<Vec3>& points, double d,
                            const CrossingJudgementOptions& options, const SegmentArcs* arcs,
                            std::vector<CrossingEvidence>* evidence) {
  Polyline3& rope = *rope_W;
  evidence->clear();
  if (rope.size() < 2) return AnalyzeInferredRope(rope);
  const auto crossings = knot::FindRopeCrossings(rope);
  std::vector<double> arc(rope.size(), 0);
  for (std::size_t i = 1; i < rope.size(); ++i) arc[i] = arc[i - 1] + (rope[i] - rope[i - 1]).norm();

  struct Lift {
    int piece;
    double t;
    double z;
  };
  std::vector<Lift> lifts;
  std::vector<CrossingEvidence> judged;
  for (const auto& c : crossings) {
    CrossingEvidence ev;
    ev.label = c.label;
    const double s_first = std::min(c.s_over_m, c.s_under_m), s_second = std::max(c.s_over_m, c.s_under_m);
    int piece[2];
    double t[2];
    if (!LocateOnPolyline(rope, arc, c.p_xy_m, s_first, &piece[0], &t[0]) ||
        !LocateOnPolyline(rope, arc, c.p_xy_m, s_second, &piece[1], &t[1])) {
      judged.push_back(ev);
      continue;
    }
    Vec2 dir[2], normal[2];
    for (int k = 0; k < 2; ++k) {
      dir[k] = (rope[piece[k] + 1].head<2>() - rope[piece[k]].head<2>()).normalized();
      normal[k] = Vec2(-dir[k].y(), dir[k].x());
    }
    std::vector<double> heights[2];
    for (const auto& q : points) {
      const Vec2 rel = q.head<2>() - c.p_xy_m;
      for (int k = 0; k < 2; ++k) {
        const double along = std::abs(rel.dot(dir[k]));
        if (along < options.near_diameters * d || along > options.far_diameters * d) continue;
        if (std::abs(rel.dot(normal[k])) > options.lateral_diameters * d) continue;
        if (std::abs(rel.dot(normal[1 - k])) < options.other_exclusion_diameters * d) continue;
        heights[k].push_back(q.z());
      }
    }
    ev.points_first = static_cast<int>(heights[0].size());
    ev.points_second = static_cast<int>(heights[1].size());
    if (ev.points_first >= options.min_points && ev.points_second >= options.min_points) {
      ev.height_first_m = Quantile(heights[0], options.height_quantile);
      ev.height_second_m = Quantile(heights[1], options.height_quantile);
      if (ev.height_first_m != ev.height_second_m) ev.from_points = true;
    }
    // Beside heights that hardly differ (both windows on a pile) are settled by the vote
    // of the points at the crossing: its top is the over strand's.
    const bool ambiguous =
        !ev.from_points || std::abs(ev.height_first_m - ev.height_second_m) < options.top_ambiguity_diameters * d;
    if (arcs && options.top_radius_diameters > 0 && ambiguous) {
      const double r2 = std::pow(options.top_radius_diameters * d, 2);
      std::vector<std::pair<double, int>> near;  // (height, point)
      for (int i = 0; i < static_cast<int>(points.size()); ++i)
        if ((points[i].head<2>() - c.p_xy_m).squaredNorm() <= r2) near.emplace_back(points[i].z(), i);
      if (!near.empty()) {
        std::vector<double> h(near.size());
        for (std::size_t k = 0; k < near.size(); ++k) h[k] = near[k].first;
        const double top = Quantile(h, options.top_quantile);
        int votes[2] = {0, 0};
        double top_z = 0;
        for (const auto& [z, i] : near) {
          if (z < top) continue;
          top_z = std::max(top_z, z);
          const int pos = arcs->position_of_point[i];
          if (pos < 0) continue;
          const double reach = arcs->half_length_m[pos] + d;
          const double e0 = std::abs(arcs->centre_arc_m[pos] - s_first);
          const double e1 = std::abs(arcs->centre_arc_m[pos] - s_second);
          if (std::min(e0, e1) > reach) continue;  // a third strand on top, or a stray segment
          ++votes[e0 < e1 ? 0 : 1];
        }
        ev.top_votes_first = votes[0];
        ev.top_votes_second = votes[1];
        const int total = votes[0] + votes[1];
        const int winner = votes[0] >= votes[1] ? 0 : 1;
        if (total >= options.top_min_votes && votes[winner] >= options.top_vote_share * total) {
          ev.from_top = ev.from_points = true;
          ev.height_first_m = winner == 0 ? top_z : top_z - 0.5 * d;
          ev.height_second_m = winner == 1 ? top_z : top_z - 0.5 * d;
        }
      }
    }
    if (ev.from_points) {
      for (int k = 0; k < 2; ++k) {
        const double z = k == 0 ? ev.height_first_m : ev.height_second_m;
        // Two vertices just around the crossing carry the judged height, so that the
        // height at the crossing itself is exactly the judged one.
        const double len = (rope[piece[k] + 1].head<2>() - rope[piece[k]].head<2>()).norm();
        const double dt = std::min(0.05 * d / std::max(len, 1e-9), 0.25);
        lifts.push_back({piece[k], std::clamp(t[k] - dt, 1e-3, 1 - 1e-3), z});
        lifts.push_back({piece[k], std::clamp(t[k] + dt, 1e-3, 1 - 1e-3), z});
      }
    }
    judged.push_back(ev);
  }
  if (!lifts.empty()) {
    std::sort(lifts.begin(), lifts.end(), [](const Lift& a, const Lift& b) {
      return a.piece != b.piece ? a.piece < b.piece : a.t < b.t;
    });
    Polyline3 out;
    std::size_t next = 0;
    for (int i = 0; i < static_cast<int>(rope.size()); ++i) {
      out.push_back(rope[i]);
      for (; next < lifts.size() && lifts[next].piece == i; ++next) {
        Vec3 p = rope[i] + lifts[next].t * (rope[i + 1] - rope[i]);
        p.z() = lifts[next].z;
        out.push_back(p);
      }
    }
    rope = std::move(out);
  }
  knot::RopeKnotSummary summary = AnalyzeInferredRope(rope);
  // Evidence in the order of the summary's crossings, matched by position.
  for (const auto& c : summary.crossings) {
    const CrossingEvidence* match = nullptr;
    double best = 1e300;
    for (std::size_t k = 0; k < crossings.size(); ++k) {
      const double dist = (crossings[k].p_xy_m - c.p_xy_m).norm();
      if (dist < best) {
        best = dist;
        match = &judged[k];
      }
    }
    CrossingEvidence ev = match ? *match : CrossingEvidence{};
    ev.label = c.label;
    evidence->push_back(ev);
  }
  return summary;
}

}  // namespace

knot::RopeKnotSummary JudgeCrossings(Polyline3* rope_W, const std::vector<Vec3>& points, double d,
                                     const CrossingJudgementOptions& options, std::vector<CrossingEvidence>* evidence) {
  Validate(options);
  return Judge(rope_W, points, d, options, nullptr, evidence);
}

knot::RopeKnotSummary JudgeCrossings(Polyline3* rope_W, const std::vector<Vec3>& points,
                                     const perception::SegmentSet& segments, const Ordering& ordering,
                                     const CrossingJudgementOptions& options, std::vector<CrossingEvidence>* evidence) {
  Validate(options);
  SegmentArcs arcs;
  arcs.position_of_point.assign(points.size(), -1);
  const Polyline3& rope = *rope_W;
  TANGLED_CHECK(ordering.empty() || rope.size() == ordering.size() + 2,
                "JudgeCrossings: the rope must be RopePolyline(segments, ordering)");
  double arc = 0;
  for (std::size_t k = 0; k < ordering.size(); ++k) {
    arc += (rope[k + 1] - rope[k]).norm();  // vertex k + 1 is the centre of ordering[k]
    const auto& seg = segments.segments.at(ordering[k].segment);
    arcs.centre_arc_m.push_back(arc);
    arcs.half_length_m.push_back(0.5 * seg.length_m);
    for (int i : seg.point_indices)
      if (i >= 0 && i < static_cast<int>(points.size())) arcs.position_of_point[i] = static_cast<int>(k);
  }
  return Judge(rope_W, points, segments.rope_diameter_m, options, &arcs, evidence);
}

InferResult InferRope(const io::PointCloud& cloud, const Model& model, const InferOptions& options) {
  Validate(options.filter);
  Validate(options.crossings);
  const auto t_start = Clock::now();
  InferResult result;
  result.perception = perception::Perceive(cloud, options.perception);
  if (!result.ok()) {
    result.total_ms = MsSince(t_start);
    return result;
  }
  auto t0 = Clock::now();
  const auto& segments = result.perception.segments;
  const Scorer scorer(segments, model);
  result.filter = RunParticleFilter(scorer, segments, options.filter);
  result.ordering_ms = MsSince(t0);

  t0 = Clock::now();
  result.rope_W = RopePolyline(segments, result.filter.best);
  result.knot = JudgeCrossings(&result.rope_W, result.perception.rope_points_W, segments, result.filter.best,
                               options.crossings, &result.evidence);
  // Which ordered segment each strand of a crossing is on: the nearest centre by arc length.
  std::vector<double> arc(result.rope_W.size(), 0);
  for (std::size_t i = 1; i < arc.size(); ++i) arc[i] = arc[i - 1] + (result.rope_W[i] - result.rope_W[i - 1]).norm();
  auto segment_at = [&](const Vec2& p) {
    int best = -1;
    double best_d = 1e300;
    for (const auto& s : result.filter.best) {
      const double dist = (segments.segments[s.segment].center_W.head<2>() - p).norm();
      if (dist < best_d) {
        best_d = dist;
        best = s.segment;
      }
    }
    return best;
  };
  for (std::size_t k = 0; k < result.knot.crossings.size() && k < result.evidence.size(); ++k) {
    const auto& c = result.knot.crossings[k];
    // The ordered segment nearest to the crossing along each strand.
    auto nearest_along = [&](double s) {
      int best = -1;
      double best_d = 1e300;
      for (std::size_t i = 1; i + 1 < result.rope_W.size(); ++i) {
        if (std::abs(arc[i] - s) < best_d) {
          best_d = std::abs(arc[i] - s);
          best = static_cast<int>(i);
        }
      }
      return best;
    };
    const int over_vertex = nearest_along(c.s_over_m), under_vertex = nearest_along(c.s_under_m);
    // Map polyline vertices back to the ordering by position (lifts added vertices).
    result.evidence[k].over_segment = over_vertex >= 0 ? segment_at(result.rope_W[over_vertex].head<2>()) : -1;
    result.evidence[k].under_segment = under_vertex >= 0 ? segment_at(result.rope_W[under_vertex].head<2>()) : -1;
  }
  result.crossings_ms = MsSince(t0);
  result.total_ms = MsSince(t_start);
  return result;
}

}  // namespace tangled::inference
