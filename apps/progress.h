// Progress of long work on stderr: a rewritten line on a terminal, a line per 10% otherwise,
// nothing with --quiet.
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <iostream>
#include <string>

namespace skyfix::cli {

class Progress {
 public:
  Progress(std::string what, bool quiet) : what_(std::move(what)), quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}
  void operator()(int done, int total) {
    if (quiet_ || total <= 0) return;
    const int pct = static_cast<int>(100.0 * done / total);
    if (tty_) {
      std::cerr << fmt::format("\r{}: {:3d}% ({}/{})", what_, pct, done, total) << (done == total ? "\n" : "")
                << std::flush;
    } else if (pct / 10 != last_ / 10 || done == total) {
      std::cerr << fmt::format("{}: {}% ({}/{})\n", what_, pct, done, total);
    }
    last_ = pct;
  }

 private:
  std::string what_;
  bool quiet_, tty_;
  int last_ = -1;
};

}  // namespace skyfix::cli
