// Runs seampilot-cli in process for the CLI tests: exit code and both streams.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "seampilot/cli/cli.h"

namespace seampilot::test {

struct CliRun {
  int code = 0;
  std::string out, err;
};

inline CliRun runCli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = cli::run(args, out, err);
  return {code, out.str(), err.str()};
}

}  // namespace seampilot::test
