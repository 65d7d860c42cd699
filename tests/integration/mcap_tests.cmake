# MCAP recording (issue 7), included by this folder's CMakeLists.txt.

# The official TypeScript reader @mcap/core, pinned in mcap_conformance/package.json and
# package-lock.json, is installed into the build tree (npm ci) by this fixture, outside the
# network namespace the process tests run in. Skipped (77) without node/npm.
add_test(NAME mcap_npm_install
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap_conformance/npm_install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(mcap_npm_install PROPERTIES LABELS "process;mcap" SKIP_RETURN_CODE 77
                     TIMEOUT 300 FIXTURES_SETUP mcap_npm)

# Conformance: recordings written by coop_mcap (complete, killed with a chunk open, cut short)
# read by @mcap/core's indexed and stream readers, compared with coop_mcap's own reader.
add_executable(mcap_conformance_gen mcap_conformance/generate.cpp)
target_link_libraries(mcap_conformance_gen PRIVATE coop_mcap)
coop_project_target(mcap_conformance_gen)
add_test(NAME mcap_conformance
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap_conformance/conformance_test.sh ${CMAKE_BINARY_DIR}
                 $<TARGET_FILE:mcap_conformance_gen> $<TARGET_FILE:coop_mcap_dump>)
set_tests_properties(mcap_conformance PROPERTIES LABELS "process;mcap" SKIP_RETURN_CODE 77
                     TIMEOUT 300 FIXTURES_REQUIRED mcap_npm)

# coop_record against real publishers: kill -9 mid-run leaves a readable file; SIGTERM leaves a
# complete one that @mcap/core accepts; a lockstep recording of coop_sim loses no sample.
# (coop_add_dds_test with the npm fixture added.)
add_executable(mcap_record_test mcap_record_test.cpp)
target_link_libraries(mcap_record_test PRIVATE coop_mcap coop_dds coop_test_process GTest::gtest
                                               GTest::gtest_main)
target_compile_definitions(mcap_record_test PRIVATE
  COOP_MCAP_CONFORMANCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/mcap_conformance")
set_property(TARGET mcap_record_test PROPERTY CROSSCOMPILING_EMULATOR ${COOP_ISOLATED})
coop_project_target(mcap_record_test)
add_dependencies(mcap_record_test coop_record coop_heartbeat coop_mcap_dump coop_mcap_csv coop_sim)
gtest_discover_tests(mcap_record_test PROPERTIES LABELS process TIMEOUT 120
                     FIXTURES_REQUIRED mcap_npm DISCOVERY_TIMEOUT 60)
