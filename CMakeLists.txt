cmake_minimum_required(VERSION 3.22)
project(coop VERSION 0.1.0 DESCRIPTION "Multi-process middleware for a camera UAV + N UGV team"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COOP_WITH_DDS "Build the DDS layer, the agents and the process-level tests" ON)
option(COOP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(COOP_TSAN "Build with ThreadSanitizer" OFF)
option(COOP_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
# Unity builds: each target's sources compiled a few at a time in one translation unit, so the
# heavy headers (Fast DDS, spdlog/fmt, Eigen, GoogleTest) are parsed once per batch. About half
# the build time on this 2-core machine. A file whose file-local names clash with a sibling's
# is left out of its batch (SKIP_UNITY_BUILD_INCLUSION, next to the target).
option(COOP_UNITY_BUILD "Compile each target's sources in batches (faster builds)" ON)
if(COOP_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()
# The libraries every process links (DDS types, DDS layer, runtime, scenario files) are shared by
# default: their code is then mapped once for the whole team instead of once per executable,
# which is most of what a lone process (simulator, controller, recorder) adds to its PSS.
option(COOP_SHARED_CORE "Build the libraries common to every process as shared libraries" ON)
if(COOP_SHARED_CORE)
  set(COOP_CORE_LIBRARY_TYPE SHARED)
else()
  set(COOP_CORE_LIBRARY_TYPE STATIC)
endif()
set(COOP_SKIP_DIRS "" CACHE STRING "Source areas to leave out of this build (e.g. \"control;sim\"), for partial builds")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CoopWarnings)
include(CoopSanitizers)

# Every dependency comes from a Debian package, found by its CMake config or module.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
if(COOP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
if(COOP_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  include(CoopIdl)
endif()

enable_testing()

add_subdirectory(idl)
add_subdirectory(core)
if(NOT "sim" IN_LIST COOP_SKIP_DIRS)
  add_subdirectory(sim)
endif()
if(COOP_WITH_DDS)
  add_subdirectory(agents)
endif()
add_subdirectory(tests)
