skyfix_plugin(live SOURCES live.cc LIBS skyfix::sensors opencv_imgproc)
