# seampilot_cli: the command-line front end's commands (no Qt), linked by the thin
# seampilot-cli executable and by the CLI tests.
file(GLOB SEAMPILOT_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
seampilot_add_library(seampilot_cli
  SOURCES ${SEAMPILOT_CLI_SOURCES}
  LINK seampilot_core seampilot_robot)
