coop_add_unit_test(coop_runtime_test
  SOURCES options_test.cpp rate_loop_test.cpp stream_stats_test.cpp stop_test.cpp marks_test.cpp
          qos_settings_test.cpp decimator_test.cpp sim_clock_estimate_test.cpp
          realtime_test.cpp chain_latency_test.cpp repeat_limiter_test.cpp qos_match_test.cpp
  LIBS coop_runtime)
