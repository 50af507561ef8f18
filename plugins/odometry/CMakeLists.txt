skyfix_plugin(odometry SOURCES odometry.cc LIBS skyfix::estimators skyfix::sensors)
