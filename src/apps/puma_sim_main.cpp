// seampilot-puma-sim: the PUMA 761 controller simulator on a pseudo-terminal.
// The simulator itself lands with the PUMA-link issue; this entry point answers --help.
#include <CLI/CLI.hpp>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"seampilot-puma-sim: plays the PUMA 761 controller side of the DDCMP/ALTER link on a\n"
               "pseudo-terminal (prints the device path to give to seampilot --port)."};
  app.set_version_flag("--version", "seampilot-puma-sim 0.1.0");
  double cycle_ms = 28.0;
  app.add_option("--cycle-ms", cycle_ms, "ALTER cycle period in milliseconds")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? 0 : 2;
  }
  std::cerr << "seampilot-puma-sim: the controller simulator is not built yet (PUMA-link issue)\n";
  return 1;
}
