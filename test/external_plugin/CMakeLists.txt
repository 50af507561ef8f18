# An out-of-tree plugin, built against an installed skyfix: find_package(skyfix) and one
# skyfix_add_plugin() call is all a plugin author needs.
cmake_minimum_required(VERSION 3.22)
project(skyfix_external_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(skyfix REQUIRED)
skyfix_add_plugin(scale SOURCES scale.cc OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins NO_STATIC)
