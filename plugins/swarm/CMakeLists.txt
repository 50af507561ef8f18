skyfix_plugin(swarm SOURCES swarm.cc LIBS skyfix::estimators)
