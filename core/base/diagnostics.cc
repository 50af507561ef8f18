#include "skyfix/core/base/diagnostics.h"

#include <algorithm>
#include <tuple>

namespace skyfix {

std::string SourceLocation::str() const {
  std::string s = file.empty() ? std::string("<unknown>") : file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  return s;
}

std::string Diagnostic::str() const {
  const char* kind = severity == Severity::kError ? "error" : severity == Severity::kWarning ? "warning" : "note";
  return where.str() + ": " + kind + ": " + message;
}

void Diagnostics::error(const SourceLocation& where, std::string message) {
  items_.push_back({Diagnostic::Severity::kError, where, std::move(message)});
  ++n_errors_;
}
void Diagnostics::warning(const SourceLocation& where, std::string message) {
  items_.push_back({Diagnostic::Severity::kWarning, where, std::move(message)});
}
void Diagnostics::note(const SourceLocation& where, std::string message) {
  items_.push_back({Diagnostic::Severity::kNote, where, std::move(message)});
}

std::string Diagnostics::str() const {
  std::vector<const Diagnostic*> sorted;
  for (const auto& d : items_) sorted.push_back(&d);
  std::stable_sort(sorted.begin(), sorted.end(), [](const Diagnostic* a, const Diagnostic* b) {
    return std::tie(a->where.file, a->where.line, a->where.column) <
           std::tie(b->where.file, b->where.line, b->where.column);
  });
  std::string s;
  for (const auto* d : sorted) s += d->str() + "\n";
  return s;
}

ConfigError::ConfigError(Diagnostics diagnostics)
    : Error(diagnostics.str().empty() ? std::string("invalid configuration") : diagnostics.str()),
      diagnostics_(std::move(diagnostics)) {}

}  // namespace skyfix
