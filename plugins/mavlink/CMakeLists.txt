skyfix_plugin(mavlink SOURCES plugin.cc mavlink_source.cc mavlink_sink.cc LIBS skyfix::sensors)
