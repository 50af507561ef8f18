// `skyfix validate FILE` for a config that is not a pipeline: its `kind` (core/config/
// config_kind.h) picks the command whose loader checks it, so the errors are the ones that
// command would give, at file:line:col, and nothing runs. A swarm is checked with every
// agent's graph as it would run.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace skyfix::cli {

// Exit code: kOk (prints "FILE: ok (...)") or kInvalid (the errors on stderr).
int validate_job_config(const std::string& kind, const std::string& config, const std::vector<std::string>& sets,
                        const std::function<void(const std::vector<std::filesystem::path>&)>& load_plugins);

}  // namespace skyfix::cli
