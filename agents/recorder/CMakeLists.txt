# The recorder: Recorder (MCAP channels per topic, no DDS) + coop_record (one typed reader per
# topic of the table, lockstep-aware).
add_library(coop_recorder STATIC recorder.cpp)
target_include_directories(coop_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_recorder PUBLIC coop_mcap)
coop_project_target(coop_recorder)

add_executable(coop_record main.cpp)
target_link_libraries(coop_record PRIVATE coop_recorder coop_dds coop_idl)
coop_project_target(coop_record)
