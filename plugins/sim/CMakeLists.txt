skyfix_plugin(sim SOURCES vehicle_sim.cc cage_sim.cc LIBS skyfix::sensors)
