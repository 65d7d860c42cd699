# coop_localizer_core: the relative localizer (Eigen only: no DDS, no logging), driven by plain
# structs so that tests run it without a bus. coop_localizer: the thin DDS process around it,
# with the IDL <-> core translators.
add_library(coop_localizer_core STATIC
  localizer.cpp
  geometry.cpp
  assignment.cpp)
# Unity batches: the Impl of localizer.cpp holds types of its anonymous namespace.
set_source_files_properties(localizer.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(coop_localizer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_localizer_core PUBLIC Eigen3::Eigen)
coop_project_target(coop_localizer_core)

add_executable(coop_localizer main.cpp translate.cpp)
target_link_libraries(coop_localizer PRIVATE coop_localizer_core coop_dds)
coop_project_target(coop_localizer)
