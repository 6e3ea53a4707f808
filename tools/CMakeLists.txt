# tools/ is the composition root: every subcommand lives in perch_tools so tests can call
# it; main.cc only parses the command line.
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM tool_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)

# perch report's pages inline three.js, embedded here from the copy that
# scripts/install_deps.sh vendors (nothing is fetched at build or view time).
set(PERCH_THREE_DIR ${PROJECT_SOURCE_DIR}/third_party/three)
set(three_files ${PERCH_THREE_DIR}/three.module.min.js ${PERCH_THREE_DIR}/OrbitControls.js
  ${PERCH_THREE_DIR}/VERSION)
foreach(file ${three_files})
  if(NOT EXISTS ${file})
    message(FATAL_ERROR "${file} is missing: run `bash scripts/install_deps.sh` to vendor "
      "three.js (perch report's 3D view) into third_party/three/")
  endif()
endforeach()
set(three_cc ${CMAKE_CURRENT_BINARY_DIR}/three_js.cc)
add_custom_command(OUTPUT ${three_cc}
  COMMAND ${CMAKE_COMMAND} -DTHREE_DIR=${PERCH_THREE_DIR} -DOUTPUT=${three_cc}
    -P ${PROJECT_SOURCE_DIR}/cmake/EmbedThreeJs.cmake
  DEPENDS ${three_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedThreeJs.cmake
  COMMENT "Embedding three.js from ${PERCH_THREE_DIR}" VERBATIM)

add_library(perch_tools STATIC ${tool_sources} ${three_cc})
target_include_directories(perch_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(perch_tools PUBLIC
  perch::core perch::factors perch::backend perch::frontend perch::mapping perch::landing
  perch::sim CLI11::CLI11 nlohmann_json::nlohmann_json ${OpenCV_LIBS} Ceres::ceres)
add_library(perch::tools ALIAS perch_tools)

add_executable(perch main.cc)
target_link_libraries(perch PRIVATE perch_tools)
set_target_properties(perch PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

if(PERCH_BUILD_BENCHMARKS)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
  foreach(src ${bench_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE perch_tools benchmark::benchmark)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  endforeach()
endif()

# libFuzzer targets for the file readers (scripts/fuzz.sh builds them with clang, ASan and
# UBSan, outside CI). Each links only the modules whose readers it feeds.
if(PERCH_BUILD_FUZZERS)
  function(perch_add_fuzzer name)
    add_executable(${name} fuzz/${name}.cc)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE ${ARGN})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endfunction()
  perch_add_fuzzer(trajectory_fuzz perch::core)
  perch_add_fuzzer(euroc_tables_fuzz perch::core)
  perch_add_fuzzer(sensor_yaml_fuzz perch::core)
  perch_add_fuzzer(point_cloud_fuzz perch::mapping)
  perch_add_fuzzer(config_yaml_fuzz perch::sim perch::landing)
  # The decoder alone, without the rest of perch_tools (PCL, OpenCV).
  perch_add_fuzzer(measurements_fuzz perch::backend nlohmann_json::nlohmann_json)
  target_sources(measurements_fuzz PRIVATE recorded_measurements.cc)
endif()
