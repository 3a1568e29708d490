# seampilot_gui: the Qt 6 Widgets library (windows, docks, views, workers).
file(GLOB SEAMPILOT_GUI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp"
     "${PROJECT_SOURCE_DIR}/include/seampilot/gui/*.h" "${PROJECT_SOURCE_DIR}/ui/*.ui")
seampilot_add_library(seampilot_gui
  SOURCES ${SEAMPILOT_GUI_SOURCES} "${PROJECT_SOURCE_DIR}/resources/seampilot.qrc"
  LINK seampilot_core seampilot_robot Qt6::Widgets Qt6::Charts Qt6::Network Qt6::Concurrent)
seampilot_qt_hygiene(seampilot_gui)
