# seampilot_core: OpenCV + Eigen, no Qt.
file(GLOB SEAMPILOT_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
seampilot_add_library(seampilot_core
  SOURCES ${SEAMPILOT_CORE_SOURCES}
  LINK ${OpenCV_LIBS} Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json)
target_include_directories(seampilot_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
