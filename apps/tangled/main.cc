// tangled: from an RGB-D view of a tangled rope to its knot structure and the moves that
// untangle it. Exit codes: 0 success, 1 failure (bad input, ...), 2 usage error.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <new>

#include "commands.h"
#include "tangled/core/error.h"
#include "tangled/core/version.h"
#include "tangled/inference/particle_filter.h"

namespace tangled::cli {
void PrintJson(const nlohmann::json& document) { std::cout << document.dump(2) << "\n"; }

void CreateFolder(const std::string& path, const std::string& what) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec || !std::filesystem::is_directory(path)) throw Error("cannot create " + what + " folder '" + path + "'");
}

void AddSearchFlags(CLI::App* cmd, bool* extend_ends, bool* polish_extend_ends) {
  const tangled::inference::ParticleFilterOptions defaults;
  cmd->add_flag("--extend-ends,!--no-extend-ends", *extend_ends,
                "the particle filter with (or without) the move m9, extending the ordering's ends to the nearest "
                "free segment ends (docs/PERCEPTION.md); default " + OnOff(defaults.extend_ends));
  cmd->add_flag("--polish-extend-ends,!--no-polish-extend-ends", *polish_extend_ends,
                "the final polish with (or without) m9 as a step, taken where it raises the score; default " +
                    OnOff(defaults.polish_extend_ends));
}
}  // namespace tangled::cli

int main(int argc, char** argv) {
  using namespace tangled::cli;
  CLI::App app{
      "tangled: infers a rope's knot structure from an RGB-D view and chooses the moves "
      "that untangle it.\nUnits are SI (meters); the table frame has z up."};
  app.set_version_flag("--version", tangled::Version());
  app.require_subcommand(1);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("tangled: usage error: ") + e.what() + " (see --help)\n";
  });

  Action action;
  // Subcommands, in the order of the pipeline.
  AddCloudCommands(app, action);
  AddSimCommands(app, action);
  AddKnotCommands(app, action);
  AddInferCommands(app, action);
  AddLearningCommands(app, action);
  AddExperimentCommands(app, action);

  // CLI11 reports an unknown first word only as "a subcommand is required"; name it.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known |= sub->get_name() == argv[1];
    if (!known) {
      std::cerr << "tangled: usage error: unknown subcommand '" << argv[1] << "' (see --help)\n";
      return 2;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints --help / --version, or the one-line usage error
    return code == 0 ? 0 : 2;
  }
  try {
    return action ? action() : 2;
  } catch (const tangled::Error& e) {
    std::fflush(stdout);
    std::cerr << "tangled: error: " << e.what() << "\n";
  } catch (const std::bad_alloc&) {
    std::cerr << "tangled: error: out of memory\n";
  } catch (const std::exception& e) {
    std::cerr << "tangled: error: " << e.what() << "\n";
  }
  return 1;
}
