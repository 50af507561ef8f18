add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE skyfix::core benchmark::benchmark)
add_dependencies(engine_bench skyfix_plugin_io)

add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE skyfix::sensors benchmark::benchmark)
