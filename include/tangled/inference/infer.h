// The whole of `tangled infer`: cloud -> table and segments (perception) -> ordering
// (particle filter, §IV-A) -> rope polyline -> crossings with over/under judged from the
// depth near each crossing -> intersection graph, Gauss code, knot type and untangled
// tests (knot module, §V).
#pragma once

#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/inference/particle_filter.h"
#include "tangled/inference/score.h"
#include "tangled/io/point_cloud.h"
#include "tangled/knot/rope.h"
#include "tangled/perception/perception.h"

namespace tangled::inference {

struct CrossingJudgementOptions {
  // Heights of a strand are read from rope points beside the crossing, between these
  // distances along the strand (in rope diameters): beyond the other strand's half
  // width, where the under strand is visible, and close enough to stay on the crossing.
  double near_diameters = 1.0;
  double far_diameters = 3.0;
  // Points within this lateral distance of the strand's line belong to it (diameters),
  // unless they are within `other_exclusion_diameters` of the other strand's line.
  double lateral_diameters = 0.5;
  double other_exclusion_diameters = 0.6;
  // Height quantile of a strand's points taken as its height (tops of the tube).
  double height_quantile = 0.75;
  // Fewer points than this on a strand: keep the ordering's own heights.
  int min_points = 3;
  // The over strand is the one seen at the crossing itself: the rope points within
  // top_radius_diameters (times d) of the crossing that lie in the top height quantile
  // top_quantile of those points vote for the strand whose ordered segment holds them
  // (a segment never spans a height step of the over strand's drape, so the top points
  // are the over strand's). When at least top_min_votes points vote and one strand gets a
  // share >= top_vote_share, it is over; otherwise the heights beside the crossing
  // (above) decide. The vote is asked only where those are ambiguous (below). In tight, piled knots (crossings 1-2 d apart) the windows beside a
  // crossing reach the next crossings, where a third strand may lie on top
  // (docs/PERCEPTION.md, "After the moves"). top_radius_diameters = 0 turns it off. Used
  // only by the overload of JudgeCrossings that takes the segments and the ordering.
  double top_radius_diameters = 1.3;
  double top_quantile = 0.5;
  int top_min_votes = 3;
  double top_vote_share = 0.7;
  // The vote decides only where the heights beside the crossing differ by less than this
  // (times d), or could not be read.
  double top_ambiguity_diameters = 0.3;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const CrossingJudgementOptions& options);

struct InferOptions {
  perception::PerceptionOptions perception;
  ParticleFilterOptions filter;
  CrossingJudgementOptions crossings;
};

// How the over/under of one crossing was judged.
struct CrossingEvidence {
  int label = 0;                 // as in knot::RopeCrossing
  double height_first_m = 0;     // measured height of the strand met first from end A
  double height_second_m = 0;    // ... and of the one met second
  int points_first = 0, points_second = 0;
  bool from_points = false;      // false: too few points, the ordering's heights decided
  bool from_top = false;         // the points at the crossing voted (top_radius_diameters)
  int top_votes_first = 0, top_votes_second = 0;  // their votes for each strand
  int over_segment = -1;         // index into the segments of the over strand's ordered segment
  int under_segment = -1;
};

struct InferResult {
  perception::PerceptionResult perception;
  ParticleFilterResult filter;
  Polyline3 rope_W;                   // end A to end B, table frame (meters)
  knot::RopeKnotSummary knot;         // crossings, Gauss code, knot type, untangled tests
  std::vector<CrossingEvidence> evidence;  // one per crossing, in the order of knot.crossings
  double ordering_ms = 0, crossings_ms = 0, total_ms = 0;
  bool ok() const { return perception.status == perception::PerceptionStatus::kOk; }
};

// The rope polyline of an ordering: the entry of the first segment, the centres of all
// segments (z = their top-surface heights), the exit of the last. Empty for an empty ordering.
Polyline3 RopePolyline(const perception::SegmentSet& segments, const Ordering& ordering);

// knot::AnalyzeRope of an inferred rope, unless it has more than `max_crossings`
// crossings: then only the crossings, the Gauss code, the intersection graph and the
// paper's untangled test are filled in, with knot "unknown", the rigorous test undecided
// and no plan (their search takes minutes on a thousand crossings, which only a wrong
// ordering produces; the knots of the paper have at most a dozen).
inline constexpr int kMaxAnalysedCrossings = 60;
knot::RopeKnotSummary AnalyzeInferredRope(const Polyline3& rope_W, int max_crossings = kMaxAnalysedCrossings);

// Finds the crossings of `rope_W`, judges each crossing's over/under from the rope points
// beside it (options), rewrites the heights of the polyline at the crossings accordingly
// and analyses it with AnalyzeInferredRope. `rope_W` is updated in place.
knot::RopeKnotSummary JudgeCrossings(Polyline3* rope_W, const std::vector<Vec3>& rope_points_W,
                                     double rope_diameter_m, const CrossingJudgementOptions& options,
                                     std::vector<CrossingEvidence>* evidence);

// The same, with the over strand judged first by which strand's ordered segments hold the
// top points at the crossing (CrossingJudgementOptions::top_radius_diameters), falling
// back to the heights beside it. `rope_W` must be RopePolyline(segments, ordering) and
// `points_W` the rope points the segments index into.
knot::RopeKnotSummary JudgeCrossings(Polyline3* rope_W, const std::vector<Vec3>& points_W,
                                     const perception::SegmentSet& segments, const Ordering& ordering,
                                     const CrossingJudgementOptions& options, std::vector<CrossingEvidence>* evidence);

// Runs everything on `cloud`. Scene outcomes (no table, no rope) are in
// result.perception.status, with the later stages left empty. Throws tangled::Error for
// invalid options.
InferResult InferRope(const io::PointCloud& cloud, const Model& model, const InferOptions& options = {});

}  // namespace tangled::inference
