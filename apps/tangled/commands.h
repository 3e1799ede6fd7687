// The subcommands of the `tangled` program. Each Add*Command function adds its
// subcommands to `app`; when one of them is chosen on the command line, its parse
// callback stores the work to run in `action`, which main() then runs, so that all
// errors of the work itself reach main()'s single error channel.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace tangled::cli {

// Returns the process exit code: 0 on success, 1 on failure.
using Action = std::function<int()>;

// (one declaration per module with commands)
void AddCloudCommands(CLI::App& app, Action& action);  // cmd_cloud.cc: cloud-info, cloud-convert
void AddSimCommands(CLI::App& app, Action& action);    // cmd_sim.cc: simulate, dataset
void AddInferCommands(CLI::App& app, Action& action);  // cmd_infer.cc: infer
void AddKnotCommands(CLI::App& app, Action& action);   // cmd_knot.cc: knot
void AddLearningCommands(CLI::App& app, Action& action);  // cmd_learning.cc: train, eval
void AddExperimentCommands(CLI::App& app, Action& action);  // cmd_experiments.cc: plan, untangle, experiment, table3, action-trials, train-actions, demo

// Prints `document` as indented JSON to stdout, with a final newline.
void PrintJson(const nlohmann::json& document);

// "on" or "off": a flag's default in its help text.
inline std::string OnOff(bool on) { return on ? "on" : "off"; }

// The search's flags (`infer`, `eval`): --[no-]extend-ends (m9 as a move of the particle
// filter) and --[no-]polish-extend-ends (m9 as a step of the polish); their defaults are
// inference::ParticleFilterOptions'.
void AddSearchFlags(CLI::App* cmd, bool* extend_ends, bool* polish_extend_ends);

// Creates folder `path` (and its parents) unless it exists; throws tangled::Error
// "cannot create <what> folder '<path>'" when it cannot.
void CreateFolder(const std::string& path, const std::string& what);

}  // namespace tangled::cli
