// Private to seampilot_cli: each command file adds its subcommand to the app and, when
// the subcommand is chosen, sets the action that run() calls after parsing.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>

#include "seampilot/core/error.h"

namespace seampilot::cli {

// Returns ok, or the failure to print (exit 1). A UsageError exception means exit 2.
using Action = std::function<Status(std::ostream& out)>;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void addSynthCommand(CLI::App& app, Action& action);
void addRobotCommands(CLI::App& app, Action& action);  // pose, jog, send (robot_commands.cpp)
void addPathCommand(CLI::App& app, Action& action);
void addCalibrateCommand(CLI::App& app, Action& action);  // calibrate intrinsics|stereo|handeye|dlt|psvs

}  // namespace seampilot::cli
