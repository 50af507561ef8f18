skyfix_plugin(features SOURCES features.cc LIBS skyfix::estimators)
