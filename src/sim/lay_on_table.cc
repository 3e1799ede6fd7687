#include "tangled/sim/lay_on_table.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "curve_util.h"
#include "tangled/core/error.h"

namespace tangled::sim {

using internal::PolylineLength;
using internal::ResampleByChord;
using internal::SegmentDistanceXY;

void LayOptions::Validate() const {
  auto fail = [](const std::string& field, double v, const std::string& need) {
    throw Error("LayOptions::" + field + " = " + std::to_string(v) + "; must be " + need);
  };
  if (!(link_length_m >= 0)) fail("link_length_m", link_length_m, ">= 0");
  if (max_links < 4) fail("max_links", max_links, ">= 4");
  if (!(clearance_diameters >= 1)) fail("clearance_diameters", clearance_diameters, ">= 1");
  if (!(stack_gap_diameters >= 1)) fail("stack_gap_diameters", stack_gap_diameters, ">= 1");
  if (!(max_slope > 0 && max_slope <= 1)) fail("max_slope", max_slope, "in (0, 1]");
}

namespace {

// One round of stacking on joints whose z is the height and `intent` the input heights:
// raises the higher strand of every close pair to sit on the lower one. Returns the
// number of pairs that needed raising.
int StackOnce(Polyline3& joints, const std::vector<double>& intent, double d,
              const LayOptions& options) {
  const int n = static_cast<int>(joints.size()) - 1;  // links
  const double clearance = options.clearance_diameters * d;
  const double gap = options.stack_gap_diameters * d;
  int raised = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 3; j < n; ++j) {
      double ta, tb;
      const double dist = SegmentDistanceXY(joints[i], joints[i + 1], joints[j], joints[j + 1],
                                            &ta, &tb);
      if (dist >= clearance) continue;
      const double zi_intent = (1 - ta) * intent[i] + ta * intent[i + 1];
      const double zj_intent = (1 - tb) * intent[j] + tb * intent[j + 1];
      // Ties (no preference in the input) keep the earlier strand below.
      const bool i_over = zi_intent > zj_intent;
      const int over = i_over ? i : j, under = i_over ? j : i;
      const double t_under = i_over ? tb : ta;
      const double z_under = (1 - t_under) * joints[under].z() + t_under * joints[under + 1].z();
      const double need = z_under + gap;
      for (int k : {over, over + 1}) {
        // Raise every shortfall, count only those beyond 2 % of a diameter.
        if (joints[k].z() < need - 0.02 * d) ++raised;
        joints[k].z() = std::max(joints[k].z(), need);
      }
    }
  }
  // Spread the lifts so no link is steeper than max_slope (only ever raising).
  const double drop = options.max_slope * PolylineLength(joints) / std::max(n, 1);
  for (int k = 1; k <= n; ++k) joints[k].z() = std::max(joints[k].z(), joints[k - 1].z() - drop);
  for (int k = n - 1; k >= 0; --k) joints[k].z() = std::max(joints[k].z(), joints[k + 1].z() - drop);
  return raised;
}

}  // namespace

LaidRope LayOnTable(const Polyline3& curve_W, const RopeParameters& rope,
                    const LayOptions& options) {
  options.Validate();
  if (curve_W.size() < 2) throw Error("rope curve has fewer than 2 points");
  for (const Vec3& p : curve_W) {
    if (!p.allFinite()) throw Error("rope curve has a non-finite point");
  }
  const double d = rope.diameter_m;
  const double r = 0.5 * d;

  // Flatten, remembering the input heights as the stacking intent.
  Polyline3 flat = curve_W;
  for (Vec3& p : flat) p.z() = 0;
  const double length = PolylineLength(flat);
  double l = options.link_length_m;
  if (l == 0) l = std::max({1.5 * d, 0.014, length / options.max_links});
  if (length < 4 * l) {
    throw Error("rope curve is " + std::to_string(length) + " m long in the table plane; at least " +
                std::to_string(4 * l) + " m (4 links) are needed");
  }

  // The stacking intent of resampled points: the input heights, carried along by the
  // resampling's positions on the curve it resampled.
  auto carry = [](const std::vector<double>& values, const std::vector<double>& where) {
    std::vector<double> out(where.size());
    for (std::size_t k = 0; k < where.size(); ++k) {
      const std::size_t seg = std::min(static_cast<std::size_t>(where[k]), values.size() - 2);
      const double t = where[k] - static_cast<double>(seg);
      out[k] = (1 - t) * values[seg] + t * values[seg + 1];
    }
    return out;
  };
  std::vector<double> input_z(curve_W.size());
  for (std::size_t k = 0; k < curve_W.size(); ++k) input_z[k] = curve_W[k].z();

  LaidRope laid;
  laid.link_length_m = l;
  std::vector<double> where;
  Polyline3 joints = ResampleByChord(flat, l, &where);
  std::vector<double> intent = carry(input_z, where);
  for (Vec3& p : joints) p.z() = r;
  for (int round = 0; round < 8; ++round) {
    int iterations = 0;
    while (StackOnce(joints, intent, d, options) > 0 && ++iterations < 60) {
    }
    // Heights lengthen the links: resample the 3D curve to equal links again and check.
    joints = ResampleByChord(joints, l, &where);
    intent = carry(intent, where);
    Polyline3 check = joints;
    if (StackOnce(check, intent, d, options) == 0) break;
  }
  Polyline3 check = joints;
  laid.stack_conflicts = StackOnce(check, intent, d, options);
  laid.joints_W = joints;
  return laid;
}

}  // namespace tangled::sim
