# skyfix::sensors — what sensor data means physically and how it is read.
skyfix_add_module(sensors
  SOURCES io/csv.cc io/image_folder.cc io/udp.cc io/link_auth.cc io/link_datagram.cc io/link_receiver.cc io/photo_metadata.cc io/ulog.cc io/dataflash.cc io/mavlink_messages.cc io/mavlink_frame.cc io/mavlink_transport.cc io/mavlink_clock.cc io/mavlink_link.cc io/mavlink_sensors.cc io/mavlink_streams.cc io/dataset.cc io/nmea.cc io/track_files.cc io/byte_stream.cc io/point_files.cc io/multiview_dataset.cc io/gpsd.cc io/video_capture.cc io/mcap_writer.cc io/foxglove_topics.cc io/foxglove_server.cc io/mcap_reader.cc camera/camera_model.cc camera/gray_image.cc map/geo_raster.cc map/dem.cc
    gnss/gnss_track.cc gnss/lever_arm.cc
    sim/world.cc sim/sensor_noise.cc sim/trajectory.cc sim/renderer.cc sim/simulator.cc sim/terrain.cc sim/query_frames.cc sim/vehicle.cc sim/cage.cc sim/cage_render.cc
  PUBLIC_LIBS skyfix::core opencv_imgproc opencv_imgcodecs
  PRIVATE_LIBS nlohmann_json::nlohmann_json exiv2lib tomlplusplus::tomlplusplus GDAL::GDAL OpenSSL::Crypto opencv_videoio ZLIB::ZLIB PkgConfig::ZSTD
    PkgConfig::LZ4)
target_compile_definitions(skyfix_sensors PRIVATE SKYFIX_HAVE_ZSTD SKYFIX_HAVE_LZ4)

if(SKYFIX_BUILD_TESTS)
  skyfix_add_test(sensors_test
    SOURCES camera/camera_model_test.cc io/photo_metadata_test.cc io/ulog_test.cc io/byte_stream_test.cc map/geo_raster_test.cc map/dem_test.cc sim/simulator_test.cc
      gnss/gnss_test.cc io/link_auth_test.cc io/link_receiver_test.cc io/merged_records_test.cc io/mavlink_test.cc io/dataflash_test.cc sim/vehicle_test.cc sim/sensor_noise_test.cc sim/cage_test.cc io/multiview_dataset_test.cc io/foxglove_topics_test.cc
    LIBS skyfix::sensors opencv_calib3d GDAL::GDAL
    LABELS unit)
  target_compile_definitions(sensors_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# ROS 2 pose topics over Cyclone DDS (sensors/io/dds_pose.h): a library of its own, so that only
# the dds plugin and its test link DDS. The ROS 2 types are compiled from IDL by idlc.
idlc_generate(TARGET skyfix_ros2_types FILES io/ros2/PoseStamped.idl WARNINGS no-implicit-extensibility)
add_library(skyfix_dds SHARED io/dds_pose.cc)
add_library(skyfix::dds ALIAS skyfix_dds)
target_include_directories(skyfix_dds PUBLIC $<BUILD_INTERFACE:${SKYFIX_INCLUDE_ROOT}>)
target_link_libraries(skyfix_dds PUBLIC skyfix::core PRIVATE skyfix_ros2_types CycloneDDS::ddsc)
set_target_properties(skyfix_dds PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
install(TARGETS skyfix_dds LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
