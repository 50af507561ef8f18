// What a config file is, and which command reads it: its top-level `kind` key.
//
//   kind = "pipeline"     # skyfix run / validate / graph / skyfix-deploy
//
// A file without the key is a pipeline (the default `skyfix run` reads). Every loader checks
// the key of the file it is given, so `skyfix georef pipeline.toml` says what the file is and
// which command reads it, and `skyfix validate FILE` checks any kind with its command's schema.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

struct ConfigKind {
  const char* name;     // the value of `kind`
  const char* command;  // the command that reads it ("" for a file other configs point at)
  const char* what;     // one line for configs/README.md and messages
};
const std::vector<ConfigKind>& config_kinds();
const ConfigKind* find_config_kind(const std::string& name);

// The file's `kind` ("pipeline" when it has none). A file that cannot be read or parsed, or a
// `kind` that is not a string or names no kind, is reported in `d` (the parse error is left to
// the loader, which reports it at its place) and gives "".
std::string config_kind_of(const std::filesystem::path& file, Diagnostics& d);

// `found` (a file's `kind`, written at `where`) against the kind a command reads: an error
// that says what the file is and which command to give it to.
void check_config_kind(const std::string& found, const SourceLocation& where, const std::string& expected,
                       Diagnostics& d);

}  // namespace skyfix
