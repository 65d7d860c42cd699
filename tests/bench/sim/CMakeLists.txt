# Benchmarks of the world simulator models.
coop_add_benchmark(coop_sim_world_bench SOURCES world_bench.cpp LIBS coop_sim_model)
