skyfix_plugin(matching SOURCES matching.cc LIBS skyfix::estimators)
