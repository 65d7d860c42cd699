# coop_runtime: process plumbing without DDS (options, stop handling, fixed-rate loop, logging,
# clocks, stream statistics). Unit-testable on its own.
add_library(coop_runtime ${COOP_CORE_LIBRARY_TYPE}
  src/options.cpp
  src/rate_loop.cpp
  src/stop.cpp
  src/logging.cpp
  src/stream_stats.cpp
  src/marks.cpp
  src/qos_settings.cpp
  src/realtime.cpp
  src/chain_latency.cpp
  src/qos_match.cpp)
target_include_directories(coop_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_runtime PUBLIC spdlog::spdlog Threads::Threads)
coop_project_target(coop_runtime)
