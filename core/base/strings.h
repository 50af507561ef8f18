// Small string helpers shared by config parsing and error messages.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skyfix {

// Edit distance: insert, delete, substitute and swap two neighbours cost 1 each.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `name`, when it is close enough to be a likely typo:
// at most max(1, len/3) edits, case-insensitive. Ties go to the first candidate.
std::optional<std::string> closest_match(std::string_view name, const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" or "" when nothing is close.
std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates);

std::string join(const std::vector<std::string>& parts, std::string_view separator);
std::vector<std::string> split(std::string_view s, char separator);
std::string trim(std::string_view s);
// ASCII lower case.
std::string to_lower(std::string_view s);
// The inside of a JSON string literal: quotes and backslashes escaped, control characters
// as \u00XX.
std::string json_escape(std::string_view s);

// `v` with exactly `decimals` digits after the point ("12.340"); never "-0.000" (a value that
// rounds to zero prints as zero). Reports and tables.
std::string format_fixed(double v, int decimals);

}  // namespace skyfix
