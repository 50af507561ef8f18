skyfix_plugin(recording SOURCES plugin.cc port_selection.cc mcap_sink.cc foxglove_server.cc LIBS skyfix::sensors)
