// The plugin ABI: one C entry point per shared library.
//
//   extern "C" const skyfix_plugin* skyfix_plugin_v1();
//
// A plugin library declares itself once, in one of its source files:
//
//   SKYFIX_PLUGIN(io, "0.1.0", "MIT", "files in and out: image folders, CSV logs, sinks",
//                 skyfix::make_node_type<ImageFolderSource>(),
//                 skyfix::make_node_type<CsvSink>())
//
// and is built with skyfix_add_plugin(io SOURCES ...) (CMake), which exports skyfix_plugin_v1()
// from the shared form and keeps skyfix_plugin_io_v1() for static linking.
//
// The loader reads only the first three fields before it has checked them: abi_version, then
// compiler_tag (the C++ objects behind node_types are only safe to touch when the plugin was
// built by the same compiler and standard library as the host), then framework_version.
// Bump SKYFIX_PLUGIN_ABI_VERSION whenever NodeType, NodeContract, Node or Packet change layout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/version.h"

#define SKYFIX_PLUGIN_ABI_VERSION 4u

#define SKYFIX_STRINGIFY2(x) #x
#define SKYFIX_STRINGIFY(x) SKYFIX_STRINGIFY2(x)
#if defined(__clang__)
#define SKYFIX_COMPILER_ID "clang-" SKYFIX_STRINGIFY(__clang_major__)
#elif defined(__GNUC__)
#define SKYFIX_COMPILER_ID "gcc-" SKYFIX_STRINGIFY(__GNUC__)
#else
#define SKYFIX_COMPILER_ID "unknown"
#endif
#if defined(_GLIBCXX_USE_CXX11_ABI)
#define SKYFIX_STDLIB_ID "libstdc++-cxx11abi" SKYFIX_STRINGIFY(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define SKYFIX_STDLIB_ID "libc++"
#else
#define SKYFIX_STDLIB_ID "unknown-stdlib"
#endif
// Identifies the C++ ABI the plugin's C++ objects were built for.
#define SKYFIX_COMPILER_TAG SKYFIX_COMPILER_ID ";" SKYFIX_STDLIB_ID ";cxx" SKYFIX_STRINGIFY(__cplusplus)

#define SKYFIX_PLUGIN_EXPORT __attribute__((visibility("default")))

extern "C" {
struct skyfix_plugin {
  std::uint32_t abi_version;       // SKYFIX_PLUGIN_ABI_VERSION
  const char* compiler_tag;        // SKYFIX_COMPILER_TAG
  const char* framework_version;   // SKYFIX_VERSION_STRING of the headers it was built with
  const char* name;                // library name, matches skyfix_add_plugin(NAME)
  const char* version;
  const char* license;             // SPDX identifier
  const char* doc;                 // one line
  const skyfix::NodeType* node_types;
  std::size_t node_type_count;
};
}

#define SKYFIX_PLUGIN(NAME, VERSION, LICENSE, DOC, ...)                                              \
  extern "C" SKYFIX_PLUGIN_EXPORT const skyfix_plugin* skyfix_plugin_##NAME##_v1() {                  \
    static const std::vector<skyfix::NodeType> types = {__VA_ARGS__};                                \
    static const skyfix_plugin plugin = {SKYFIX_PLUGIN_ABI_VERSION, SKYFIX_COMPILER_TAG,             \
                                         SKYFIX_VERSION_STRING, #NAME, VERSION, LICENSE, DOC,         \
                                         types.data(), types.size()};                                 \
    return &plugin;                                                                                   \
  }
