#include "tangled/experiments/table3.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

#include "tangled/core/error.h"

#include "tangled/sim/rope_type.h"

namespace tangled::experiments {
namespace {

// The paper's Table III (Lui & Saxena, "Tangled: Learning to Untangle Ropes with RGB-D
// Perception", IROS 2013): node, rope, move inference, move execution, untangled (%),
// #steps, optimal #steps.
struct PaperRow {
  const char* name;
  double node, rope, move, execution, untangled, steps, optimal;
};
constexpr PaperRow kPaper[] = {
    {"nylon", 82.7, 43.5, 95.7, 69.6, 80.0, 4.50, 2.75},   {"hose", 76.1, 34.8, 78.3, 95.7, 100.0, 4.60, 2.80},
    {"manila", 70.2, 28.6, 60.7, 64.3, 40.0, 4.00, 2.50},  {"poly", 78.5, 33.3, 87.5, 62.5, 80.0, 4.75, 2.75},
    {"power", 60.7, 12.1, 78.8, 66.7, 83.3, 5.40, 2.60},   {"average", 72.6, 29.0, 79.4, 71.0, 76.9, 4.75, 2.70},
};

struct Tally {
  int episodes = 0, perceptions = 0, moves = 0, untangled = 0;
  long nodes_right = 0, nodes_total = 0;
  int ropes_right = 0, moves_correct = 0, moves_ok = 0, wrong_stops = 0;
  double steps = 0, optimal = 0, optimal_all = 0;
  int optimal_all_count = 0;

  void Add(const EpisodeResult& e) {
    ++episodes;
    for (const StepRecord& s : e.steps) {
      ++perceptions;
      nodes_right += s.match.nodes_right;
      nodes_total += s.match.nodes_total;
      ropes_right += s.match.int_graph && s.match.nodes_right == s.match.nodes_total;
      if (s.action) {
        ++moves;
        moves_correct += s.move_correct;
        moves_ok += s.execution_ok;
      }
    }
    if (e.optimal_moves >= 0) {
      optimal_all += e.optimal_moves;
      ++optimal_all_count;
    }
    wrong_stops += e.perceived_untangled && !e.untangled;
    if (e.untangled) {
      ++untangled;
      steps += e.moves;
      optimal += std::max(e.optimal_moves, 0);
    }
  }

  Table3Row Row(const std::string& name) const {
    auto share = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    Table3Row r;
    r.name = name;
    r.episodes = episodes;
    r.perceptions = perceptions;
    r.moves = moves;
    r.untangled_episodes = untangled;
    r.wrong_untangled_stops = wrong_stops;
    r.node_inference = share(static_cast<double>(nodes_right), static_cast<double>(nodes_total));
    r.rope_inference = share(ropes_right, perceptions);
    r.move_inference = share(moves_correct, moves);
    r.move_execution = share(moves_ok, moves);
    r.untangled = share(untangled, episodes);
    r.steps = share(steps, untangled);
    r.optimal_steps = share(optimal, untangled);
    r.optimal_steps_all = share(optimal_all, optimal_all_count);
    std::tie(r.untangled_ci95_low, r.untangled_ci95_high) = WilsonInterval95(untangled, episodes);
    return r;
  }
};

nlohmann::json RowJson(const Table3Row& r) {
  return {{"episodes", r.episodes},
          {"perceptions", r.perceptions},
          {"moves", r.moves},
          {"node_inference", r.node_inference},
          {"rope_inference", r.rope_inference},
          {"move_inference", r.move_inference},
          {"move_execution", r.move_execution},
          {"untangled", r.untangled},
          {"untangled_episodes", r.untangled_episodes},
          {"untangled_ci95", {r.untangled_ci95_low, r.untangled_ci95_high}},
          {"wrong_untangled_stops", r.wrong_untangled_stops},
          {"steps", r.steps},
          {"optimal_steps", r.optimal_steps},
          {"optimal_steps_all", r.optimal_steps_all}};
}

std::string Percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100 * fraction);
  return buf;
}

std::string Fixed(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", value);
  return buf;
}

std::string ConfigurationName(const EpisodeResult& e) {
  return std::to_string(e.configuration) + (e.configuration_name.empty() ? "" : " " + e.configuration_name);
}

}  // namespace

std::pair<double, double> WilsonInterval95(int successes, int trials) {
  TANGLED_CHECK(successes >= 0 && successes <= trials, "WilsonInterval95: successes outside 0..trials");
  if (trials == 0) return {0.0, 1.0};
  const double z = 1.959963984540054;  // the normal distribution's 97.5th percentile
  const double n = trials, p = successes / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n);
  // Exact at the ends (the closed form leaves rounding noise of ~1e-17 there).
  return {successes == 0 ? 0.0 : std::max(0.0, centre - half), successes == trials ? 1.0 : std::min(1.0, centre + half)};
}

std::vector<Table3Row> Table3ByConfiguration(const std::vector<EpisodeResult>& episodes) {
  std::map<int, std::pair<std::string, Tally>> by_configuration;
  Tally all;
  for (const EpisodeResult& e : episodes) {
    auto& [name, tally] = by_configuration[e.configuration];
    if (name.empty()) name = ConfigurationName(e);
    tally.Add(e);
    all.Add(e);
  }
  std::vector<Table3Row> rows;
  for (const auto& [configuration, named] : by_configuration) {
    rows.push_back(named.second.Row(named.first));
    rows.back().configuration = configuration;
  }
  rows.push_back(all.Row("average"));
  return rows;
}

std::vector<Table3Row> Table3(const std::vector<EpisodeResult>& episodes) {
  std::vector<Table3Row> rows;
  Tally all;
  for (sim::RopeType type : sim::AllRopeTypes()) {
    const std::string name = sim::ToString(type);
    Tally t;
    for (const EpisodeResult& e : episodes)
      if (e.rope == name) t.Add(e);
    if (t.episodes > 0) rows.push_back(t.Row(name));
  }
  for (const EpisodeResult& e : episodes) all.Add(e);
  rows.push_back(all.Row("average"));
  return rows;
}

nlohmann::json Table3Json(const std::vector<EpisodeResult>& episodes) {
  nlohmann::json by_rope = nlohmann::json::object(), paper = nlohmann::json::object();
  const std::vector<Table3Row> rows = Table3(episodes);
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) by_rope[rows[i].name] = RowJson(rows[i]);
  nlohmann::json by_configuration = nlohmann::json::object();
  const std::vector<Table3Row> configurations = Table3ByConfiguration(episodes);
  for (std::size_t i = 0; i + 1 < configurations.size(); ++i) {
    nlohmann::json row = RowJson(configurations[i]);
    row["name"] = configurations[i].name;
    by_configuration[std::to_string(configurations[i].configuration)] = row;
  }
  for (const PaperRow& p : kPaper) {
    paper[p.name] = {{"node_inference", p.node / 100}, {"rope_inference", p.rope / 100},
                     {"move_inference", p.move / 100}, {"move_execution", p.execution / 100},
                     {"untangled", p.untangled / 100}, {"steps", p.steps},
                     {"optimal_steps", p.optimal}};
  }
  return {{"episodes", episodes.size()}, {"by_rope", by_rope}, {"by_configuration", by_configuration},
          {"average", RowJson(rows.back())}, {"paper", paper}};
}

std::string Table3Markdown(const std::vector<EpisodeResult>& episodes) {
  std::ostringstream out;
  out << "| | episodes | Node inference | Rope inference | Move inference | Move execution | Untangled | "
         "#steps | optimal #steps |\n|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<Table3Row> rows = Table3(episodes);
  for (const Table3Row& r : rows) {
    out << "| " << r.name << " | " << r.episodes << " | " << Percent(r.node_inference) << " | "
        << Percent(r.rope_inference) << " | " << Percent(r.move_inference) << " | " << Percent(r.move_execution)
        << " | " << Percent(r.untangled) << " | " << (r.untangled_episodes ? Fixed(r.steps) : "-") << " | "
        << (r.untangled_episodes ? Fixed(r.optimal_steps) : "-") << " |\n";
  }
  const Table3Row& average = rows.back();
  out << "\nUntangled " << average.untangled_episodes << " of " << average.episodes << " ("
      << Percent(average.untangled) << "; 95 % Wilson interval " << Percent(average.untangled_ci95_low) << " to "
      << Percent(average.untangled_ci95_high) << "); " << average.wrong_untangled_stops
      << " stopped as untangled while the true rope was not.\n\nBy knot configuration:\n\n"
         "| configuration | episodes | Untangled | 95 % interval | #steps | optimal #steps | wrong \"untangled\" "
         "stops |\n|---|---|---|---|---|---|---|\n";
  for (const Table3Row& r : Table3ByConfiguration(episodes)) {
    out << "| " << r.name << " | " << r.episodes << " | " << r.untangled_episodes << " (" << Percent(r.untangled)
        << ") | " << Percent(r.untangled_ci95_low) << " to " << Percent(r.untangled_ci95_high) << " | "
        << (r.untangled_episodes ? Fixed(r.steps) : "-") << " | "
        << (r.untangled_episodes ? Fixed(r.optimal_steps) : "-") << " | " << r.wrong_untangled_stops << " |\n";
  }
  out << "\nThe paper's Table III (PR2 robot, real ropes):\n\n"
         "| | Node inference | Rope inference | Move inference | Move execution | Untangled | #steps | "
         "optimal #steps |\n|---|---|---|---|---|---|---|---|\n";
  for (const PaperRow& p : kPaper) {
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.2f | %.2f |\n",
                  p.name, p.node, p.rope, p.move, p.execution, p.untangled, p.steps, p.optimal);
    out << line;
  }
  return out.str();
}

}  // namespace tangled::experiments
