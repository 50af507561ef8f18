skyfix_plugin(io
  SOURCES plugin.cc image_folder.cc csv_log.cc signal_source.cc sinks.cc flow.cc link.cc ulog_source.cc dataflash_source.cc dataset_source.cc health.cc
  LIBS skyfix::sensors opencv_imgcodecs)
