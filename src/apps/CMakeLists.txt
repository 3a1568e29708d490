# Thin executables: each is a main() over the libraries.
add_executable(seampilot-cli cli_main.cpp)
target_link_libraries(seampilot-cli PRIVATE seampilot_cli seampilot_warnings)

add_executable(seampilot-puma-sim puma_sim_main.cpp)
target_link_libraries(seampilot-puma-sim PRIVATE seampilot_robot seampilot_warnings)

install(TARGETS seampilot-cli seampilot-puma-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(SEAMPILOT_GUI_ENABLED)
  add_executable(seampilot main.cpp)
  target_link_libraries(seampilot PRIVATE seampilot_gui seampilot_warnings)
  seampilot_qt_hygiene(seampilot)
  install(TARGETS seampilot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES "${PROJECT_SOURCE_DIR}/resources/seampilot.desktop" DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES "${PROJECT_SOURCE_DIR}/resources/icons/seampilot.svg"
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
endif()
