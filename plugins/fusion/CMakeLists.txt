skyfix_plugin(fusion SOURCES fusion.cc LIBS skyfix::estimators)
