# In-tree helpers: one call declares a module, a plugin or a test (COLMAP/Ceres style).
include(GoogleTest)
include(${CMAKE_CURRENT_LIST_DIR}/SkyfixPlugin.cmake)

# skyfix_add_module(NAME SOURCES src... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# A shared library skyfix_<NAME> with alias skyfix::<NAME>, exported and installed with its headers.
function(skyfix_add_module NAME)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(skyfix_${NAME} SHARED ${M_SOURCES})
  add_library(skyfix::${NAME} ALIAS skyfix_${NAME})
  set_target_properties(skyfix_${NAME} PROPERTIES EXPORT_NAME ${NAME} OUTPUT_NAME skyfix_${NAME}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_include_directories(skyfix_${NAME} PUBLIC
    $<BUILD_INTERFACE:${SKYFIX_INCLUDE_ROOT}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(skyfix_${NAME} PUBLIC ${M_PUBLIC_LIBS} PRIVATE ${M_PRIVATE_LIBS})
  install(TARGETS skyfix_${NAME} EXPORT skyfixTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/skyfix/${NAME}
    FILES_MATCHING PATTERN "*.h" PATTERN "*_test.h" EXCLUDE PATTERN "runtime.h" EXCLUDE)
endfunction()

# skyfix_plugin(NAME SOURCES ... [LIBS ...]): an in-tree plugin, built into build/lib/skyfix/plugins.
# Each is listed in the global property SKYFIX_PLUGINS, which skyfix-deploy links (apps/).
function(skyfix_plugin NAME)
  skyfix_add_plugin(${NAME} ${ARGN} OUTPUT_DIR ${SKYFIX_PLUGIN_OUTPUT_DIR} INSTALL_DIR ${SKYFIX_INSTALL_PLUGIN_DIR})
  set_property(GLOBAL APPEND PROPERTY SKYFIX_PLUGINS ${NAME})
endfunction()

# skyfix_add_test(NAME SOURCES src... [LIBS ...] [LABELS ...] [SERIAL] [ONE_PROCESS]): one gtest binary, each
# test its own ctest entry.
# SANITIZE_ENV: extra environment for this binary's tests in sanitized builds only.
# SERIAL: its tests run alone (ctest RUN_SERIAL): they pace themselves on the wall clock.
# ONE_PROCESS: the whole binary is one ctest entry named NAME, so a suite's shared setup (a
# simulated flight, a reference run) is made once for all its tests.
# The labels `make test-asan` runs (its ctest -L). In a sanitizer build (SKYFIX_SANITIZE) a test
# binary with none of them (accuracy, realtime, long: whole pipelines, run by `make test`) is
# left out of `all` and registers no test, so the sanitizer build compiles only what it runs.
set(SKYFIX_SANITIZE_LABELS unit engine plugins cli)

function(skyfix_add_test NAME)
  cmake_parse_arguments(T "SERIAL;ONE_PROCESS" "" "SOURCES;LIBS;LABELS;SANITIZE_ENV" ${ARGN})
  set(sanitized FALSE)
  foreach(label ${T_LABELS})
    if(label IN_LIST SKYFIX_SANITIZE_LABELS)
      set(sanitized TRUE)
    endif()
  endforeach()
  set(left_out "")
  if(SKYFIX_SANITIZE AND NOT sanitized)
    set(left_out EXCLUDE_FROM_ALL)  # still a target: others may name it
  endif()
  add_executable(${NAME} ${left_out} ${T_SOURCES})
  target_link_libraries(${NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  if(left_out)
    return()
  endif()
  set(env "SKYFIX_PLUGIN_PATH=${SKYFIX_TEST_PLUGIN_DIR}/good" "SKYFIX_LOG_LEVEL=warn")
  if(SKYFIX_SANITIZE AND T_SANITIZE_ENV)
    list(APPEND env ${T_SANITIZE_ENV})
  endif()
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  if(T_ONE_PROCESS)
    add_test(NAME ${NAME} COMMAND ${NAME})
    set_tests_properties(${NAME} PROPERTIES LABELS "${T_LABELS}" ENVIRONMENT "${env}" RUN_SERIAL ${serial})
  else()
    gtest_discover_tests(${NAME} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}" ENVIRONMENT "${env}"
      RUN_SERIAL ${serial})
  endif()
endfunction()
