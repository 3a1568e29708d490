#include <iostream>
#include <string>
#include <vector>

#include "seampilot/cli/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> arguments(argv + 1, argv + argc);
  return seampilot::cli::run(arguments, std::cout, std::cerr);
}
