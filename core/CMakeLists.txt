# skyfix::core — the engine, the plugin ABI/loader, params, config and the shared messages.
configure_file(version.h.in ${CMAKE_BINARY_DIR}/generated/skyfix/core/version.h @ONLY)

skyfix_add_module(core
  SOURCES
    base/diagnostics.cc base/strings.cc base/json_writer.cc base/log.cc base/time.cc
    msg/message.cc msg/foxglove.cc msg/packet.cc msg/estimates.cc msg/health.cc
    params/params.cc
    config/graph_spec.cc config/config.cc config/config_kind.cc
    graph/contract.cc graph/describe.cc graph/node.cc graph/registry.cc graph/graph.cc graph/input_state.cc graph/bad_input.cc graph/file_checks.cc
    graph/runtime.cc graph/health_monitor.cc graph/run_stats.cc graph/trace.cc graph/inline_node.cc graph/replay_executor.cc graph/realtime_executor.cc
    plugin/plugin_loader.cc
    geo/geodesy.cc geo/frames.cc
  PUBLIC_LIBS Eigen3::Eigen opencv_core spdlog::spdlog fmt::fmt Threads::Threads
  PRIVATE_LIBS tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS} ${GEOGRAPHICLIB_LIBRARY})
target_include_directories(skyfix_core PUBLIC $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>)
install(FILES ${CMAKE_BINARY_DIR}/generated/skyfix/core/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/skyfix/core)
set_source_files_properties(plugin/plugin_loader.cc PROPERTIES COMPILE_DEFINITIONS
  "SKYFIX_INSTALL_PREFIX=\"${CMAKE_INSTALL_PREFIX}\";SKYFIX_INSTALL_PLUGIN_DIR=\"${SKYFIX_INSTALL_PLUGIN_DIR}\";SKYFIX_BUILD_PLUGIN_DIR=\"${SKYFIX_PLUGIN_OUTPUT_DIR}\"")

if(SKYFIX_BUILD_TESTS)
  skyfix_add_test(core_test
    SOURCES base/strings_test.cc base/time_test.cc params/params_test.cc config/config_test.cc graph/input_state_test.cc
            graph/graph_test.cc graph/feedback_test.cc msg/foxglove_test.cc geo/geodesy_test.cc geo/frames_test.cc
    LIBS skyfix::core
    LABELS unit)
endif()
