// Diagnostics: every problem found in a config or a graph, collected before stopping.
//
// Validation never stops at the first problem. Each check appends to a Diagnostics list, and
// the caller prints them all, one per line, in the compiler format users' editors understand:
//
//   configs/vgps.toml:12:7: error: unknown parameter 'n_featurs' for node 'features' (sift); did you mean 'n_features'?
//
// Use Error for failures at run time (a node that throws, a file that cannot be opened).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace skyfix {

// Where something was written: a file with 1-based line and column, or a pseudo-file such as
// "<command line>" for --set overrides. line 0 means "the file as a whole".
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;

  std::string str() const;  // "file:line:col", "file:line" or "file"
};

struct Diagnostic {
  enum class Severity { kError, kWarning, kNote };
  Severity severity = Severity::kError;
  SourceLocation where;
  std::string message;

  std::string str() const;  // "file:line:col: error: message"
};

class Diagnostics {
 public:
  void error(const SourceLocation& where, std::string message);
  void warning(const SourceLocation& where, std::string message);
  void note(const SourceLocation& where, std::string message);

  bool has_errors() const { return n_errors_ > 0; }
  int error_count() const { return n_errors_; }
  const std::vector<Diagnostic>& items() const { return items_; }
  // Every diagnostic, one per line, in file/line/column order (insertion order for ties).
  std::string str() const;

 private:
  std::vector<Diagnostic> items_;
  int n_errors_ = 0;
};

// A failure at run time. what() says what went wrong, where, and what to do.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A config or graph that failed validation; carries every diagnostic.
class ConfigError : public Error {
 public:
  explicit ConfigError(Diagnostics diagnostics);
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  Diagnostics diagnostics_;
};

}  // namespace skyfix
