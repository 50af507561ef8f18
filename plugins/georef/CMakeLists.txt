skyfix_plugin(georef SOURCES georef.cc LIBS skyfix::estimators)
