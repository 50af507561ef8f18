add_subdirectory(plugins)

# The test kit: NodeRunner and the contract suites, for this project's tests and plugin authors.
add_library(skyfix_testkit STATIC kit/node_runner.cc kit/contracts.cc)
target_link_libraries(skyfix_testkit PUBLIC skyfix::core skyfix::sensors GTest::gtest)

set(test_defs SKYFIX_TEST_PLUGIN_DIR="${SKYFIX_TEST_PLUGIN_DIR}" SKYFIX_PLUGIN_DIR="${SKYFIX_PLUGIN_OUTPUT_DIR}"
  SKYFIX_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

skyfix_add_test(engine_test SOURCES engine_test.cc LIBS skyfix_testkit skyfix::sensors LABELS engine)
skyfix_add_test(plugin_loader_test SOURCES plugin_loader_test.cc LIBS skyfix::core skyfix_plugin_io_static LABELS engine)
skyfix_add_test(io_plugins_test SOURCES io_plugins_test.cc LIBS skyfix_testkit skyfix::sensors exiv2lib opencv_imgcodecs
  LABELS plugins)
skyfix_add_test(cli_test SOURCES cli_test.cc LIBS skyfix::sensors LABELS cli)
skyfix_add_test(docs_test SOURCES docs_test.cc LIBS skyfix_testkit LABELS cli)
skyfix_add_test(deploy_test SOURCES deploy_test.cc LIBS skyfix::sensors LABELS accuracy)
skyfix_add_test(configs_test SOURCES configs_test.cc LIBS skyfix_testkit skyfix::sensors skyfix::estimators LABELS plugins)
skyfix_add_test(vision_plugins_test SOURCES vision_plugins_test.cc LIBS skyfix_testkit skyfix::estimators LABELS plugins)
skyfix_add_test(vgps_data_test SOURCES vgps_data_test.cc LIBS skyfix::sensors LABELS accuracy)
skyfix_add_test(bench_test SOURCES bench_test.cc LIBS skyfix::sensors LABELS cli)
skyfix_add_test(odometry_plugins_test SOURCES odometry_plugins_test.cc LIBS skyfix_testkit LABELS plugins)
skyfix_add_test(outputs_test SOURCES outputs_test.cc LIBS skyfix_testkit skyfix::sensors LABELS plugins)
skyfix_add_test(live_test SOURCES live_test.cc LIBS skyfix_testkit skyfix::sensors opencv_videoio opencv_imgproc LABELS plugins
  SANITIZE_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
skyfix_add_test(georef_plugins_test SOURCES georef_plugins_test.cc LIBS skyfix_testkit opencv_imgproc LABELS plugins)
skyfix_add_test(swarm_test SOURCES swarm_test.cc LIBS skyfix_testkit skyfix::sensors LABELS plugins)
skyfix_add_test(ground_plugins_test SOURCES ground_plugins_test.cc LIBS skyfix_testkit skyfix::estimators LABELS plugins)
skyfix_add_test(ground_pipeline_test SOURCES ground_pipeline_test.cc LIBS skyfix::estimators LABELS accuracy)
skyfix_add_test(reference_views_test SOURCES reference_views_test.cc LIBS skyfix::sensors LABELS accuracy)
skyfix_add_test(odometry_fusion_test SOURCES odometry_fusion_test.cc LIBS skyfix::estimators LABELS accuracy)
skyfix_add_test(terrain_test SOURCES terrain_test.cc LIBS skyfix::estimators LABELS accuracy)
skyfix_add_test(realtime_fusion_test SOURCES realtime_fusion_test.cc LIBS skyfix::estimators LABELS realtime SERIAL
  ONE_PROCESS)
skyfix_add_test(dds_test SOURCES dds_test.cc LIBS skyfix_testkit skyfix::dds CycloneDDS::ddsc LABELS plugins)
# The ROS 2 type's header only: its descriptor comes from libskyfix_dds (one definition, as ASan's
# ODR check wants).
target_include_directories(dds_test PRIVATE $<TARGET_PROPERTY:skyfix_ros2_types,INTERFACE_INCLUDE_DIRECTORIES>)
skyfix_add_test(mavlink_plugins_test SOURCES mavlink_plugins_test.cc LIBS skyfix_testkit skyfix::sensors LABELS plugins)
# The autopilot link against node-mavlink (npm, installed by scripts/mavlink/install.sh).
skyfix_add_test(mavlink_peer_test SOURCES mavlink_peer_test.cc LIBS skyfix::estimators skyfix::sensors LABELS realtime SERIAL
  ONE_PROCESS)
# MCAP recordings against @mcap/core (npm, installed by scripts/mcap/install.sh).
skyfix_add_test(mcap_peer_test SOURCES mcap_peer_test.cc LIBS skyfix::sensors nlohmann_json::nlohmann_json LABELS plugins)
skyfix_add_test(swarm_trial_test SOURCES swarm_trial_test.cc LIBS skyfix::sensors LABELS realtime SERIAL ONE_PROCESS)
skyfix_add_test(faults_test SOURCES faults_test.cc LIBS skyfix_testkit skyfix::sensors opencv_imgcodecs opencv_imgproc
  LABELS plugins)
skyfix_add_test(long_accuracy_test SOURCES long_accuracy_test.cc LIBS skyfix::estimators LABELS long)
set(pipeline_tests engine_test plugin_loader_test io_plugins_test cli_test docs_test deploy_test configs_test vision_plugins_test vgps_data_test bench_test
  odometry_fusion_test terrain_test odometry_plugins_test outputs_test live_test georef_plugins_test realtime_fusion_test mavlink_peer_test mcap_peer_test mavlink_plugins_test long_accuracy_test
  reference_views_test swarm_test swarm_trial_test dds_test ground_plugins_test ground_pipeline_test faults_test)
foreach(t ${pipeline_tests})
  target_compile_definitions(${t} PRIVATE ${test_defs})
endforeach()
# A deployment binary with a config built in (test Cli.DeployBinaryRunsItsEmbeddedConfig).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/embedded/pipeline.toml
"# Embedded into skyfix-deploy-embedded by test/CMakeLists.txt.
[[node]]
name = \"src\"
type = \"signal_source\"
duration_s = 0.5
[[node]]
name = \"out\"
type = \"csv_sink\"
path = \"embedded_out.csv\"
inputs = { in = \"src\" }
")
skyfix_add_deploy_binary(skyfix-deploy-embedded PLUGINS io CONFIG ${CMAKE_CURRENT_BINARY_DIR}/embedded/pipeline.toml)

# The tests load these at run time; make sure they are built first.
add_custom_target(skyfix_test_plugins DEPENDS skyfix_plugin_io skyfix_plugin_features skyfix_plugin_matching skyfix_plugin_outlier_filters skyfix_plugin_map_localization skyfix_plugin_odometry skyfix_plugin_fusion skyfix_plugin_outputs skyfix_plugin_georef skyfix_plugin_ground skyfix_plugin_swarm skyfix_plugin_sim skyfix_plugin_dds skyfix_plugin_live skyfix_plugin_testkit skyfix_plugin_duplicate
  skyfix_test_bad_abi skyfix_test_missing_symbol skyfix skyfix-deploy skyfix-deploy-embedded)
foreach(t ${pipeline_tests})
  add_dependencies(${t} skyfix_test_plugins)
endforeach()

# find_package(skyfix) after install, an out-of-tree plugin, loaded via SKYFIX_PLUGIN_PATH.
add_test(NAME ExternalPlugin.BuildsAgainstInstalledPackageAndRuns
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/external_plugin/run.sh ${CMAKE_BINARY_DIR})
set_tests_properties(ExternalPlugin.BuildsAgainstInstalledPackageAndRuns PROPERTIES LABELS install
  ENVIRONMENT "SKYFIX_PLUGIN_PATH=" TIMEOUT 300)
