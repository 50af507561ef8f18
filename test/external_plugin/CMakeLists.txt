# Out-of-tree plugins, built against an installed skyfix: find_package(skyfix) and one
# skyfix_add_plugin() call each is all a plugin author needs.
cmake_minimum_required(VERSION 3.22)
project(skyfix_external_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(skyfix REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d)
skyfix_add_plugin(scale SOURCES scale.cc OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins NO_STATIC)
skyfix_add_plugin(kaze SOURCES kaze.cc LIBS opencv_features2d opencv_imgproc OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins NO_STATIC)
