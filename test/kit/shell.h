// Runs a shell command for the CLI and pipeline tests: exit code and stdout+stderr together.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace skyfix::testing {

struct ShellResult {
  int code = -1;  // the exit status; -1 when the command did not exit normally
  std::string output;
};

inline ShellResult run_shell(const std::string& cmd) {
  ShellResult r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// run_shell, its output appended to `output` (one log over several commands): the exit code.
inline int sh(const std::string& cmd, std::string& output) {
  ShellResult r = run_shell(cmd);
  output += r.output;
  return r.code;
}

}  // namespace skyfix::testing
