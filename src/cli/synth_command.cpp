#include "commands.h"

namespace seampilot::cli {

void addSynthCommand(CLI::App& app, Action& action) {
  auto* command = app.add_subcommand("synth", "Render a synthetic scene with known 3D seams (in progress)");
  command->callback([&action] { action = [](std::ostream&) { return Status::error("synth: not built yet"); }; });
}

}  // namespace seampilot::cli
