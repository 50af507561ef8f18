// `skyfix swarm CONFIG`: starts a leader and N followers, one `skyfix run` process each (the
// agents' own configs, joined by signed UDP links on this machine), waits for the leader to
// land, stops the followers, collects every agent's log and outputs into one folder, and
// reports and plots how well the formation held (estimators/evaluation/formation.h).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix::cli {

// The [swarm] and [links] sections, for `skyfix describe swarm`.
std::vector<std::pair<std::string, std::vector<ParamSpec>>> swarm_schema();

// Adds the subcommand; the returned function runs it when it was parsed (else returns -1).
// `load_plugins` loads the plugins (their parameter defaults place the followers).
std::function<int()> add_swarm_command(CLI::App& app, std::function<void()> load_plugins);

// `skyfix swarm --validate CONFIG`: the config and every agent's graph as it would run (its
// files too); starts nothing. An exit code.
int validate_swarm(const std::string& config, const std::vector<std::string>& sets,
                   const std::function<void()>& load_plugins);

}  // namespace skyfix::cli
