# The command line: a library shared by the dynamic binary and fixed deployment binaries.
add_library(skyfix_cli STATIC cli.cc cli_map.cc cli_eval.cc cli_bench.cc cli_georef.cc cli_swarm.cc cli_ground.cc)
target_link_libraries(skyfix_cli PUBLIC skyfix::core CLI11::CLI11 PRIVATE skyfix::sensors skyfix::estimators
  tomlplusplus::tomlplusplus)
target_compile_definitions(skyfix_cli PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(skyfix main.cc)
target_link_libraries(skyfix PRIVATE skyfix_cli)
install(TARGETS skyfix RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# skyfix-deploy: the io plugin linked in, no dlopen (the static registration path).
add_executable(skyfix-deploy deploy_main.cc)
target_link_libraries(skyfix-deploy PRIVATE skyfix_cli skyfix_plugin_io_static)
install(TARGETS skyfix-deploy RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `skyfix bench` draws its plots with this script (python3-matplotlib).
install(PROGRAMS ${CMAKE_SOURCE_DIR}/scripts/plot_bench.py DESTINATION ${CMAKE_INSTALL_DATADIR}/skyfix/scripts)
# The shipped pipelines: `skyfix locate` and the bench's photo data sets run configs/vgps.toml.
install(DIRECTORY ${CMAKE_SOURCE_DIR}/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/skyfix/configs)
