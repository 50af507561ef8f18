skyfix_plugin(map_localization SOURCES tile_matcher.cc LIBS skyfix::estimators skyfix::sensors)
