# The command line: a library shared by the dynamic binary and fixed deployment binaries.
add_library(skyfix_cli STATIC cli.cc cli_map.cc cli_eval.cc)
target_link_libraries(skyfix_cli PUBLIC skyfix::core CLI11::CLI11 PRIVATE skyfix::sensors skyfix::estimators)

add_executable(skyfix main.cc)
target_link_libraries(skyfix PRIVATE skyfix_cli)
install(TARGETS skyfix RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# skyfix-deploy: the io plugin linked in, no dlopen (the static registration path).
add_executable(skyfix-deploy deploy_main.cc)
target_link_libraries(skyfix-deploy PRIVATE skyfix_cli skyfix_plugin_io_static)
install(TARGETS skyfix-deploy RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
