# coop_scenario: scenario files (protobuf text format) with located errors. No DDS.
add_library(coop_scenario ${COOP_CORE_LIBRARY_TYPE} src/scenario.cpp)
target_include_directories(coop_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_scenario PUBLIC coop_proto coop_runtime)
coop_project_target(coop_scenario)
