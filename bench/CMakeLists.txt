add_executable(engine_bench engine_bench.cc)
target_link_libraries(engine_bench PRIVATE skyfix::core benchmark::benchmark)
add_dependencies(engine_bench skyfix_plugin_io)

add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE skyfix::sensors benchmark::benchmark)

# Not a Google Benchmark: a CLI run whose figures go to docs/results.md (see its header).
add_executable(vgps_eval vgps_eval.cc)
target_link_libraries(vgps_eval PRIVATE skyfix::estimators CLI11::CLI11)

add_executable(vgps_bench vgps_bench.cc)
target_link_libraries(vgps_bench PRIVATE skyfix::estimators benchmark::benchmark)

add_executable(odometry_bench odometry_bench.cc)
target_link_libraries(odometry_bench PRIVATE skyfix::estimators benchmark::benchmark)

add_executable(ground_bench ground_bench.cc)
target_link_libraries(ground_bench PRIVATE skyfix::estimators benchmark::benchmark)

# Not a Google Benchmark: a map database at scale (open time, memory, retrieval recall,
# kidnapped localization); scripts/map_scale.sh runs the study for docs/results.md.
add_executable(map_scale map_scale.cc)
target_link_libraries(map_scale PRIVATE skyfix::estimators CLI11::CLI11)

add_executable(mavlink_bench mavlink_bench.cc)
target_link_libraries(mavlink_bench PRIVATE skyfix::sensors benchmark::benchmark)
