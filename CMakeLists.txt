# skyfix: GNSS-denied localization for drones, as plugins wired into TOML pipelines.
#
# Targets (see docs/architecture.md):
#   skyfix::core        graph engine, plugin ABI/loader, params, config, messages, geodesy
#   skyfix_plugin_*     one loadable module per plugin library, in build/lib/skyfix/plugins
#   skyfix              the command line, in build/bin
cmake_minimum_required(VERSION 3.22)
project(skyfix VERSION 0.1.0 LANGUAGES C CXX)  # C: the DDS types idlc generates

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SKYFIX_BUILD_TESTS "Build the unit, contract and pipeline tests" ON)
option(SKYFIX_BUILD_BENCH "Build the Google Benchmark micro benchmarks" ON)
option(SKYFIX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SKYFIX_FUZZ "Build only the libFuzzer targets (clang; make fuzz): every library instrumented, ASan and UBSan" OFF)
option(SKYFIX_TSAN "Build with ThreadSanitizer (make test-tsan: the engine and the realtime executor)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(SKYFIX_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib/skyfix/plugins)
set(SKYFIX_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test/plugins)
set(SKYFIX_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/skyfix/plugins)
# Installed binaries find libskyfix_core.so and each other relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../..")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
# `make` (and so CI) builds with -Werror: the project's own code stays free of warnings on the
# supported compiler (Debian 12's GCC 12). Off by default for other compilers and for the
# sanitizer and fuzz builds, whose optimisation levels warn differently.
option(SKYFIX_WERROR "treat warnings in skyfix's own code as errors" OFF)
if(SKYFIX_WERROR)
  add_compile_options(-Werror)
endif()
if(SKYFIX_SANITIZE)
  # -O1, as the AddressSanitizer documentation advises for usable speed (Debug is -O0); -g and
  # the frame pointers keep the reports' lines and stacks.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKYFIX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKYFIX_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++ (make fuzz does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKYFIX_TSAN)
  if(SKYFIX_SANITIZE)
    message(FATAL_ERROR "SKYFIX_TSAN and SKYFIX_SANITIZE cannot be combined; use separate build trees")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Include paths are rooted at the project: #include "skyfix/core/graph/graph.h".
# The build tree gets include/skyfix -> source root, so in-tree and installed headers read alike.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/include)
file(CREATE_LINK ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/include/skyfix SYMBOLIC)
set(SKYFIX_INCLUDE_ROOT ${CMAKE_BINARY_DIR}/include)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d flann video ml dnn videoio)
find_package(tomlplusplus REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)
find_package(exiv2 REQUIRED)
find_package(GDAL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # link signing (HMAC-SHA256)
find_package(CycloneDDS REQUIRED)                 # ROS 2 pose topics (dds_sink, dds_source)
find_package(ZLIB REQUIRED)                       # MCAP: CRC32
find_package(nlohmann_json 3 REQUIRED)            # the Foxglove server: what clients send
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # MCAP chunk compression
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_library(GEOGRAPHICLIB_LIBRARY GeographicLib REQUIRED)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(SkyfixHelpers)

if(SKYFIX_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(core)
add_subdirectory(sensors)
add_subdirectory(estimators)
if(SKYFIX_FUZZ)  # the fuzz build: the libraries the targets exercise, and the targets
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(plugins)
add_subdirectory(apps)
if(SKYFIX_BUILD_TESTS)
  add_subdirectory(test)
  add_subdirectory(fuzz)  # each fuzz target replays its corpus and regressions as a test
endif()
if(SKYFIX_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Package config: after `make install`, find_package(skyfix) gives skyfix::core and skyfix_add_plugin().
include(CMakePackageConfigHelpers)
install(EXPORT skyfixTargets NAMESPACE skyfix:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyfix)
configure_package_config_file(cmake/skyfixConfig.cmake.in ${CMAKE_BINARY_DIR}/skyfixConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyfix PATH_VARS SKYFIX_INSTALL_PLUGIN_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/skyfixConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/skyfixConfig.cmake ${CMAKE_BINARY_DIR}/skyfixConfigVersion.cmake
  cmake/SkyfixPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyfix)
