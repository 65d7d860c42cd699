include(GoogleTest)

# coop_add_unit_test(<name> SOURCES ... LIBS ...): a GoogleTest binary whose cases are listed by
# ctest one by one, labelled "unit" (no DDS, no processes).
function(coop_add_unit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  coop_project_target(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120)
  set_property(GLOBAL APPEND PROPERTY COOP_UNIT_TEST_TARGETS ${name})
endfunction()

# coop_add_benchmark(<name> SOURCES ... LIBS ...): a Google Benchmark binary, registered with
# ctest under the "bench" label (a short smoke run; the figures come from running it by hand).
function(coop_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT COOP_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  coop_project_target(${name})
  add_test(NAME ${name} COMMAND ${name} --benchmark_min_time=0.01)
  set_tests_properties(${name} PROPERTIES LABELS bench)
endfunction()

# Shared test support: heap-allocation counting for the no-allocation tests.
add_library(coop_test_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(coop_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
coop_project_target(coop_test_alloc_counter)

# The test drivers build at -O1 in Release: what they test is the libraries' code, built with the
# release flags (-O3), and the drivers' own code needs no more. -O1 cuts the Release build by
# about a minute on this 2-core machine. The benchmarks keep the release flags: their figures are
# the ones reported.
set(_coop_release_flags "${CMAKE_CXX_FLAGS_RELEASE}")
string(REPLACE "-O3" "-O1" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
add_subdirectory(unit)
if(COOP_WITH_DDS)
  add_subdirectory(integration)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "${_coop_release_flags}")
if(COOP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# `coop_unit_tests` builds every unit-test binary (and nothing else): the sanitizer build uses it.
get_property(_coop_unit_targets GLOBAL PROPERTY COOP_UNIT_TEST_TARGETS)
add_custom_target(coop_unit_tests DEPENDS ${_coop_unit_targets})

# The house style is applied: clang-format reports any drift (label lint).
add_test(NAME clang_format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(clang_format PROPERTIES LABELS lint SKIP_RETURN_CODE 77)
