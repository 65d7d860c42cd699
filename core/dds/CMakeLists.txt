# coop_dds: the one DDS layer (participant from XML profiles, topic table, typed writer/reader,
# agent runner). Algorithms never include it.
add_library(coop_dds ${COOP_CORE_LIBRARY_TYPE}
  src/participant.cpp
  src/shm_reclaim.cpp
  src/endpoints.cpp
  src/topics.cpp
  src/agent.cpp
  src/step_driver.cpp
  src/peer_directory.cpp)
target_include_directories(coop_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_dds PUBLIC coop_idl coop_runtime fastrtps fastcdr)
target_compile_definitions(coop_dds PRIVATE
  COOP_SOURCE_PROFILES_FILE="${CMAKE_CURRENT_SOURCE_DIR}/profiles/coop_profiles.xml")
coop_project_target(coop_dds)
