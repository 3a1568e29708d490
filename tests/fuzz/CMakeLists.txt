# libFuzzer targets (SEAMPILOT_FUZZING_ENABLED, clang): one executable per tests/fuzz/*_fuzz.cpp.
# Seed corpora in corpus/<target>/, crashers kept as regression inputs in regressions/<target>/
# (replayed by the normal test suites). docs/reliability.md says how to run them.
file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")
add_custom_target(fuzz_targets)
foreach(source ${fuzz_sources})
  get_filename_component(name "${source}" NAME_WE)
  add_executable(${name} "${source}")
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE SEAMPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE seampilot_robot seampilot_core seampilot_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets ${name})
endforeach()
