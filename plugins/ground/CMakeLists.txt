skyfix_plugin(ground SOURCES ground.cc LIBS skyfix::estimators)
