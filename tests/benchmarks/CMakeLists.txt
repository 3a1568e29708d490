# Google Benchmark programs; run them with scripts/bench (figures go to docs/performance.md).
find_package(benchmark REQUIRED)
file(GLOB benchmark_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cpp")
foreach(source ${benchmark_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE seampilot_core seampilot_robot benchmark::benchmark seampilot_warnings)
  target_compile_definitions(${name} PRIVATE SEAMPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SEAMPILOT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endforeach()
