# skyfix::sensors — what sensor data means physically and how it is read.
skyfix_add_module(sensors
  SOURCES io/csv.cc io/image_folder.cc io/udp.cc
  PUBLIC_LIBS skyfix::core
  PRIVATE_LIBS exiv2lib)
