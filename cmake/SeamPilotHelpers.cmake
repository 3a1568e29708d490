# Per-target settings only: no global flags or include paths.

add_library(seampilot_warnings INTERFACE)
target_compile_options(seampilot_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(SEAMPILOT_WERROR_ENABLED)
  target_compile_options(seampilot_warnings INTERFACE -Werror)
endif()

add_library(seampilot_sanitizers INTERFACE)
if(SEAMPILOT_SANITIZERS_ENABLED)
  target_compile_options(seampilot_sanitizers INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                        -fno-sanitize-recover=undefined)
  target_link_options(seampilot_sanitizers INTERFACE -fsanitize=address,undefined)
elseif(SEAMPILOT_TSAN_ENABLED)
  target_compile_options(seampilot_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(seampilot_sanitizers INTERFACE -fsanitize=thread)
endif()
# libFuzzer coverage in the libraries too (the fuzz targets themselves link -fsanitize=fuzzer).
if(SEAMPILOT_FUZZING_ENABLED)
  target_compile_options(seampilot_sanitizers INTERFACE -fsanitize=fuzzer-no-link)
endif()

# seampilot_add_library(NAME SOURCES... [LINK libs...])
function(seampilot_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC "${PROJECT_SOURCE_DIR}/include")
  target_link_libraries(${name} PUBLIC ${ARG_LINK} PRIVATE seampilot_warnings)
  target_link_libraries(${name} PUBLIC seampilot_sanitizers)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Qt hygiene (Tiled): no implicit char* <-> QString conversions, no Q_FOREACH.
function(seampilot_qt_hygiene target)
  target_compile_definitions(${target} PRIVATE QT_NO_CAST_FROM_ASCII QT_NO_CAST_TO_ASCII
                                               QT_NO_URL_CAST_FROM_STRING QT_NO_FOREACH)
endfunction()
