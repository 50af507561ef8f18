skyfix_plugin(outputs SOURCES outputs.cc LIBS skyfix::sensors)
