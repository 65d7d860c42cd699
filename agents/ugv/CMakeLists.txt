# coop_ugv_core: the UGV driver, odometry and obstacle-avoidance policies (Eigen only: no DDS, no
# logging, no simulator), driven by plain structs so tests run it without a bus. coop_ugv: the
# thin DDS process around it, with the IDL <-> core translators.
add_library(coop_ugv_core STATIC
  drive.cpp
  driver.cpp
  obstacle_avoidance.cpp
  odometry.cpp)
# Unity batches: drive.cpp and driver.cpp each have a file-local check_positive().
set_source_files_properties(driver.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(coop_ugv_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_ugv_core PUBLIC Eigen3::Eigen)
coop_project_target(coop_ugv_core)

add_executable(coop_ugv main.cpp ugv_node.cpp ugv_translate.cpp)
target_link_libraries(coop_ugv PRIVATE coop_ugv_core coop_dds)
coop_project_target(coop_ugv)
