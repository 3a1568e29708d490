# One GoogleTest executable per layer, each test registered as <layer>/<Suite>.<Name> so
# one layer's tests run alone: ctest -R '^core/'.
include(GoogleTest)

add_library(seampilot_test_support STATIC test_main.cpp test_support.cpp core/scene_fixtures.cpp
            core/opencv_stereo_set.cpp core/chessboard_grid_line.cpp)
target_include_directories(seampilot_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(seampilot_test_support PUBLIC seampilot_core GTest::gtest GTest::gmock PRIVATE seampilot_warnings)
target_compile_definitions(seampilot_test_support PUBLIC
  SEAMPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SEAMPILOT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  SEAMPILOT_CLI_PATH="$<TARGET_FILE:seampilot-cli>")

function(seampilot_add_test_suite layer)
  cmake_parse_arguments(ARG "" "" "LINK" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cpp")
  if(NOT sources)
    return()
  endif()
  set(target ${layer}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE seampilot_test_support ${ARG_LINK} seampilot_warnings)
  gtest_discover_tests(${target} TEST_PREFIX "${layer}/" DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT 600)
endfunction()

seampilot_add_test_suite(core LINK seampilot_core)
seampilot_add_test_suite(robot LINK seampilot_robot)
seampilot_add_test_suite(cli LINK seampilot_cli)
add_dependencies(seampilot_test_support seampilot-cli seampilot-puma-sim)
if(SEAMPILOT_GUI_ENABLED)
  seampilot_add_test_suite(gui LINK seampilot_gui Qt6::Test)
endif()

if(SEAMPILOT_BENCHMARKS_ENABLED)
  add_subdirectory(benchmarks)
endif()
if(SEAMPILOT_FUZZING_ENABLED)
  add_subdirectory(fuzz)
endif()
