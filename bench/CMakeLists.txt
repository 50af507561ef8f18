add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE skyfix::core benchmark::benchmark)
add_dependencies(engine_bench skyfix_plugin_io)
