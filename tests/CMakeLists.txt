include(GoogleTest)

add_library(perch_test_support STATIC support/test_data.cc support/synthetic_motion.cc
  support/tiny_dataset.cc)
target_include_directories(perch_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(perch_test_support PUBLIC perch::core GTest::gtest)
# Tests find ../shared/data beside the checkout; PERCH_SHARED_DATA overrides it at run time.
target_compile_definitions(perch_test_support PRIVATE
  PERCH_DEFAULT_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  PERCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# One executable per test file, so a module's tests build and run on their own.
# Files named *_data_test.cc need ../shared/data (label `data`), *_e2e_test.cc run whole
# commands (label `e2e`), the rest are `unit`.
file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cc)
foreach(src ${test_sources})
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  set(label unit)
  if(name MATCHES "_data_test$")
    set(label data)
  elseif(name MATCHES "_e2e_test$")
    set(label e2e)
  endif()
  set(target ${module}_${name})
  add_executable(${target} ${src})
    # Tests link only their own module (tests/core -> perch::core), so a module's tests build
  # without the modules above it.
  # tests/repo checks the source tree itself and links no module.
  if(module STREQUAL "repo")
    target_link_libraries(${target} PRIVATE perch_test_support GTest::gtest_main)
  else()
    target_link_libraries(${target} PRIVATE perch_test_support perch::${module} GTest::gtest_main)
  endif()
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endforeach()

find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
  set_tests_properties(clang_format PROPERTIES LABELS unit)
endif()

# perch study runs its cells as child processes of the perch executable.
foreach(target tools_study_e2e_test tools_study_slurm_e2e_test)
  add_dependencies(${target} perch)
  target_compile_definitions(${target} PRIVATE PERCH_BINARY="$<TARGET_FILE:perch>")
endforeach()
