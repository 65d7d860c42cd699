# coop_control: the paper's control law (control.md). Eigen only: no DDS, no logging, no I/O.
add_library(coop_control STATIC
  src/camera.cpp
  src/controller.cpp
  src/dense_reference.cpp
  src/formation.cpp
  src/generalized_inverse.cpp
  src/primary_task.cpp
  src/types.cpp
)
add_library(coop::control ALIAS coop_control)
# Unity batches: dense_reference.cpp (the slowest file of the build) compiles on its own, beside
# the batch, and has its own skew() like primary_task.cpp.
set_source_files_properties(src/dense_reference.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(coop_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(coop_control PUBLIC Eigen3::Eigen)
target_compile_features(coop_control PUBLIC cxx_std_17)
set_target_properties(coop_control PROPERTIES POSITION_INDEPENDENT_CODE ON)
coop_project_target(coop_control)
