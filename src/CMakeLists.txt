# Layers bottom to top; a layer never includes one above it (docs/architecture.md).
add_subdirectory(core)
add_subdirectory(robot)
add_subdirectory(cli)
if(SEAMPILOT_GUI_ENABLED)
  add_subdirectory(gui)
endif()
add_subdirectory(apps)
