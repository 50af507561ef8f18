skyfix_plugin(ground SOURCES ground.cc stereo.cc LIBS skyfix::estimators)
