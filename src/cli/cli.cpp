#include "seampilot/cli/cli.h"

#include <exception>
#include <ostream>

#include "commands.h"

namespace seampilot::cli {

int run(const std::vector<std::string>& arguments, std::ostream& out, std::ostream& err) {
  CLI::App app{
      "seampilot-cli: SeamPilot's headless front end (same core as the GUI).\n"
      "Exit codes: 0 success, 1 failure, 2 bad usage.",
      "seampilot-cli"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "seampilot-cli 0.1.0");
  Action action;
  addSynthCommand(app, action);
  addRobotCommands(app, action);
  addPathCommand(app, action);
  addCalibrateCommand(app, action);

  std::vector<std::string> reversed(arguments.rbegin(), arguments.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error, out, err);
    return code == 0 ? kExitOk : kExitUsage;
  }
  if (!action) {
    err << "seampilot-cli: no command chosen\n";
    return kExitUsage;
  }
  const std::string command = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
  try {
    const Status status = action(out);
    if (!status) {
      err << "seampilot-cli " << command << ": " << status.message() << "\n";
      return kExitFailure;
    }
    return kExitOk;
  } catch (const UsageError& error) {
    err << "seampilot-cli " << command << ": " << error.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& error) {
    err << "seampilot-cli " << command << ": internal error: " << error.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace seampilot::cli
