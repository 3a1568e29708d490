# seampilot_robot: core + libserialport, no Qt.
file(GLOB SEAMPILOT_ROBOT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
seampilot_add_library(seampilot_robot
  SOURCES ${SEAMPILOT_ROBOT_SOURCES}
  LINK seampilot_core PkgConfig::LIBSERIALPORT)
