skyfix_plugin(dds SOURCES dds.cc LIBS skyfix::dds)
