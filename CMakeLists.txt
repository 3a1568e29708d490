cmake_minimum_required(VERSION 3.22)
project(SeamPilot VERSION 0.1.0 DESCRIPTION "Camera-to-robot-path tool for weld seams" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ---- Options (COLMAP style: *_ENABLED, checked for impossible mixes) ----
option(SEAMPILOT_TESTS_ENABLED "Build the GoogleTest/QTest suites" ON)
option(SEAMPILOT_GUI_ENABLED "Build the Qt 6 GUI library and the seampilot executable" ON)
option(SEAMPILOT_BENCHMARKS_ENABLED "Build the Google Benchmark programs" ON)
option(SEAMPILOT_WERROR_ENABLED "Treat compiler warnings as errors" OFF)
option(SEAMPILOT_SANITIZERS_ENABLED "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SEAMPILOT_TSAN_ENABLED "Build with ThreadSanitizer" OFF)
option(SEAMPILOT_FUZZING_ENABLED "Build libFuzzer targets (needs clang)" OFF)

if(SEAMPILOT_SANITIZERS_ENABLED AND SEAMPILOT_TSAN_ENABLED)
  message(FATAL_ERROR "SEAMPILOT_SANITIZERS_ENABLED (ASan) and SEAMPILOT_TSAN_ENABLED cannot be combined")
endif()
if(SEAMPILOT_FUZZING_ENABLED AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SEAMPILOT_FUZZING_ENABLED needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
if(SEAMPILOT_BENCHMARKS_ENABLED AND (SEAMPILOT_SANITIZERS_ENABLED OR SEAMPILOT_TSAN_ENABLED))
  message(FATAL_ERROR "Benchmarks under sanitizers measure the sanitizer: disable SEAMPILOT_BENCHMARKS_ENABLED")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SeamPilotHelpers)

# ---- Dependencies (Debian 12 packages) ----
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d video videoio ximgproc aruco)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSERIALPORT REQUIRED IMPORTED_TARGET libserialport)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(SEAMPILOT_GUI_ENABLED)
  find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets Charts Network Concurrent Test)
  set(CMAKE_AUTOMOC ON)
  set(CMAKE_AUTOUIC ON)
  set(CMAKE_AUTORCC ON)
  set(CMAKE_AUTOUIC_SEARCH_PATHS "${CMAKE_CURRENT_SOURCE_DIR}/ui")
endif()

include(GNUInstallDirs)  # before the targets: their install() rules use CMAKE_INSTALL_*DIR
add_subdirectory(src)

if(SEAMPILOT_TESTS_ENABLED)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# ---- Install ----
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seampilot/config)
install(DIRECTORY resources/samples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seampilot/samples)
