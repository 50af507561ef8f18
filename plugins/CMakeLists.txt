add_subdirectory(io)
add_subdirectory(features)
add_subdirectory(matching)
add_subdirectory(outlier_filters)
