skyfix_plugin(map_localization SOURCES tile_matcher.cc ground_scale.cc LIBS skyfix::estimators skyfix::sensors)
