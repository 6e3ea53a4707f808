# perch_add_module(NAME DEPS ...): one folder = one library `perch_NAME`, alias `perch::NAME`.
# Sources are the folder's .cc files (recursively), so adding a file needs no CMake edit.
# The allowed dependencies are the design's include table; tests/check_includes.py enforces
# that the sources include nothing else.
function(perch_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  if(sources)
    add_library(perch_${name} STATIC ${sources})
    target_include_directories(perch_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(perch_${name} PUBLIC ${ARG_DEPS})
  else()
    add_library(perch_${name} INTERFACE)
    target_include_directories(perch_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(perch_${name} INTERFACE ${ARG_DEPS})
  endif()
  add_library(perch::${name} ALIAS perch_${name})
endfunction()
