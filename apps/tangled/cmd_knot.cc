// knot: the knot structure of a diagram or a rope: crossings, invariants, knot type, the
// untangled tests and (for open ropes) the optimal untangling plan. See docs/KNOTS.md.
#include <iostream>
#include <memory>

#include "commands.h"
#include "tangled/core/error.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/gauss_code.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/polyline_csv.h"
#include "tangled/knot/rope.h"

namespace tangled::cli {
namespace {

struct KnotOptions {
  std::string pd, gauss, polyline;
  bool json = false;
};

nlohmann::json PolynomialJson(const knot::Laurent& p) {
  return {{"lowest_power", p.LowestPower()}, {"coefficients", p.Coefficients()}};
}

int RunKnot(const KnotOptions& options, int which) {
  nlohmann::json j;
  std::string human;
  auto line = [&](const std::string& key, const std::string& value) {
    human += key + ": " + value + "\n";
  };
  if (which == 0) {  // a closed diagram
    const knot::GaussCode code = knot::GaussFromPd(knot::ParsePdCode(options.pd));
    const knot::ClosedAnalysis a = knot::AnalyzeClosedDiagram(code);
    j["input"] = "pd";
    j["crossings"] = a.crossings;
    j["simplified_crossings"] = a.simplified_crossings;
    j["pd"] = knot::ToString(knot::PdFromGauss(code));
    j["jones"] = PolynomialJson(a.jones);
    j["alexander"] = PolynomialJson(a.alexander);
    j["knot"] = a.knot;
    j["untangled"] = {{"paper", nullptr}, {"rigorous", knot::ToString(a.is_unknot)}};
    line("crossings", std::to_string(a.crossings) + " (" + std::to_string(a.simplified_crossings) +
                          " after simplifying)");
    line("knot", a.knot);
    line("jones", a.jones.ToString());
    line("alexander", a.alexander.ToString());
    line("untangled (paper)", "n/a for a closed diagram");
    line("untangled (rigorous: the unknot)", knot::ToString(a.is_unknot));
  } else {
    knot::GaussCode open;
    knot::OpenRopeAnalysis a;
    nlohmann::json crossings_detail = nlohmann::json::array();
    if (which == 1) {
      open = knot::ParseGaussCode(options.gauss, /*closed=*/false);
      a = knot::AnalyzeOpenRope(open);
      j["input"] = "gauss";
    } else {
      const Polyline3 rope = knot::ReadPolylineCsv(options.polyline);
      open = knot::RopeGaussCode(rope);
      a = knot::AnalyzeOpenRope(open, knot::RopeClosure(rope, 'A'), knot::RopeClosure(rope, 'B'));
      for (const knot::RopeCrossing& c : knot::FindRopeCrossings(rope)) {
        crossings_detail.push_back({{"label", c.label},
                                    {"p_xy_m", {c.p_xy_m.x(), c.p_xy_m.y()}},
                                    {"s_over_m", c.s_over_m},
                                    {"s_under_m", c.s_under_m},
                                    {"z_over_m", c.z_over_m},
                                    {"z_under_m", c.z_under_m},
                                    {"sign", c.sign}});
      }
      j["input"] = "polyline";
    }
    j["crossings"] = open.NumCrossings();
    j["gauss_code"] = knot::ToString(open);
    j["jones"] = PolynomialJson(a.closure_a.jones);
    j["alexander"] = PolynomialJson(a.closure_a.alexander);
    j["knot"] = a.closure_a.knot;
    j["knot_from_b"] = a.closure_b.knot;
    j["untangled"] = {{"paper", a.untangled_paper},
                      {"rigorous", knot::ToString(a.untangled_rigorous)}};
    j["optimal_moves"] = a.plan.moves;
    j["optimal_plan"] = a.plan.steps;
    if (which == 2) j["crossing_details"] = crossings_detail;
    line("crossings", std::to_string(open.NumCrossings()));
    line("gauss code", open.NumCrossings() == 0 ? "(no crossings)" : knot::ToString(open));
    line("knot (closure lifting end A)", a.closure_a.knot);
    line("knot (closure lifting end B)", a.closure_b.knot);
    line("jones (closure A)", a.closure_a.jones.ToString());
    line("alexander (closure A)", a.closure_a.alexander.ToString());
    line("untangled (paper: at most one O/U change)", a.untangled_paper ? "yes" : "no");
    line("untangled (rigorous: a closure is the unknot)", knot::ToString(a.untangled_rigorous));
    std::string plan;
    if (a.plan.moves < 0) {
      plan = "not found within the search budget";
    } else {
      plan = std::to_string(a.plan.moves) + (a.plan.moves == 1 ? " move" : " moves");
      for (std::size_t i = 0; i < a.plan.steps.size(); ++i)
        plan += (i == 0 ? ": " : ", ") + a.plan.steps[i];
    }
    line("optimal untangling plan", plan);
  }
  if (options.json) {
    PrintJson(j);
  } else {
    std::cout << human;
  }
  return 0;
}

}  // namespace

void AddKnotCommands(CLI::App& app, Action& action) {
  auto options = std::make_shared<KnotOptions>();
  CLI::App* sub = app.add_subcommand(
      "knot",
      "Knot structure of a closed diagram (--pd) or an open rope (--gauss, --polyline): "
      "crossings, Jones and Alexander polynomials, knot type, untangled tests and, for "
      "ropes, the optimal untangling plan (docs/KNOTS.md)");
  CLI::Option* pd =
      sub->add_option("--pd", options->pd,
                      "closed diagram as a PD code: 'X[1,5,2,4] X[3,1,4,6] X[5,3,6,2]' or "
                      "'[[1,5,2,4],[3,1,4,6],[5,3,6,2]]' (KnotInfo convention)");
  CLI::Option* gauss = sub->add_option(
      "--gauss", options->gauss,
      "open rope as a Gauss code from end A: 'O1+ U2+ O3+ U1+ O2+ U3+' (O/U, label, sign)");
  CLI::Option* polyline = sub->add_option(
      "--polyline", options->polyline,
      "open rope as a CSV file of x,y,z rows (meters, table frame, z up, end A first; "
      "header optional)");
  pd->excludes(gauss)->excludes(polyline);
  gauss->excludes(polyline);
  sub->add_flag("--json", options->json, "print one JSON object instead of text");
  sub->callback([options, &action, pd, gauss, polyline] {
    if (pd->count() + gauss->count() + polyline->count() != 1) {
      throw CLI::RequiredError("one of --pd, --gauss, --polyline");
    }
    const int which = pd->count() ? 0 : gauss->count() ? 1 : 2;
    action = [options, which] { return RunKnot(*options, which); };
  });
}

}  // namespace tangled::cli
