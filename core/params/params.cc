#include "skyfix/core/params/params.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/strings.h"

namespace skyfix {

const char* to_string(PathUse u) {
  switch (u) {
    case PathUse::kNone: return "";
    case PathUse::kReadFile: return "input file";
    case PathUse::kReadDir: return "input folder";
    case PathUse::kRead: return "input";
    case PathUse::kWriteFile: return "output file";
    case PathUse::kWriteDir: return "output folder";
  }
  return "";
}

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kPath: return "path";
    case ParamType::kDoubleList: return "double[]";
    case ParamType::kIntList: return "int[]";
    case ParamType::kStringList: return "string[]";
  }
  return "?";
}

namespace {
std::string quote(const std::string& s) { return "\"" + s + "\""; }
std::string num(double v) { return fmt::format("{}", v); }
}  // namespace

std::string format_value(const ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const {
      std::string s = num(d);
      if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
      return s;
    }
    std::string operator()(const std::string& s) const { return quote(s); }
    std::string operator()(const std::vector<double>& l) const {
      std::vector<std::string> p;
      for (double d : l) p.push_back((*this)(d));
      return "[" + join(p, ", ") + "]";
    }
    std::string operator()(const std::vector<std::int64_t>& l) const {
      std::vector<std::string> p;
      for (auto i : l) p.push_back(std::to_string(i));
      return "[" + join(p, ", ") + "]";
    }
    std::string operator()(const std::vector<std::string>& l) const {
      std::vector<std::string> p;
      for (const auto& s : l) p.push_back(quote(s));
      return "[" + join(p, ", ") + "]";
    }
  };
  return std::visit(V{}, v);
}

std::string ParamSpec::range_str() const {
  if (!choices.empty()) return "one of " + join(choices, ", ");
  if (min && max) return "[" + num(*min) + ", " + num(*max) + "]";
  if (min) return ">= " + num(*min);
  if (max) return "<= " + num(*max);
  return {};
}

namespace {
const char* value_kind(const ParamValue& v) {
  switch (v.index()) {
    case 0: return "a bool";
    case 1: return "an integer";
    case 2: return "a float";
    case 3: return "a string";
    case 4: return "a list of floats";
    case 5: return "a list of integers";
    case 6: return "a list of strings";
  }
  return "?";
}

std::optional<std::string> check_number(const ParamSpec& spec, double v) {
  if (std::isnan(v)) {
    // NaN is "not given" for a parameter whose default is NaN (a height that may be unknown).
    const double* d = spec.default_value ? std::get_if<double>(&*spec.default_value) : nullptr;
    if (d && std::isnan(*d)) return std::nullopt;
    return std::string("value is NaN");
  }
  if ((spec.min && v < *spec.min) || (spec.max && v > *spec.max))
    return "value " + num(v) + " is out of range " + spec.range_str();
  return std::nullopt;
}
}  // namespace

std::optional<std::string> check_param_value(const ParamSpec& spec, ParamValue& value) {
  auto wrong_type = [&]() -> std::optional<std::string> {
    return std::string("expects ") + to_string(spec.type) + ", got " + value_kind(value) + " (" +
           format_value(value) + ")";
  };
  switch (spec.type) {
    case ParamType::kBool:
      if (!std::holds_alternative<bool>(value)) return wrong_type();
      return std::nullopt;
    case ParamType::kInt:
      if (!std::holds_alternative<std::int64_t>(value)) return wrong_type();
      return check_number(spec, double(std::get<std::int64_t>(value)));
    case ParamType::kDouble:
      if (auto* i = std::get_if<std::int64_t>(&value)) value = double(*i);
      if (!std::holds_alternative<double>(value)) return wrong_type();
      return check_number(spec, std::get<double>(value));
    case ParamType::kString:
    case ParamType::kPath: {
      if (!std::holds_alternative<std::string>(value)) return wrong_type();
      const auto& s = std::get<std::string>(value);
      if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end())
        return "value \"" + s + "\" is not " + spec.range_str() + did_you_mean(s, spec.choices);
      return std::nullopt;
    }
    case ParamType::kDoubleList: {
      if (auto* il = std::get_if<std::vector<std::int64_t>>(&value)) value = std::vector<double>(il->begin(), il->end());
      if (auto* sl = std::get_if<std::vector<std::string>>(&value); sl && sl->empty()) value = std::vector<double>{};
      if (!std::holds_alternative<std::vector<double>>(value)) return wrong_type();
      for (double d : std::get<std::vector<double>>(value))
        if (auto p = check_number(spec, d)) return p;
      return std::nullopt;
    }
    case ParamType::kIntList: {
      if (auto* sl = std::get_if<std::vector<std::string>>(&value); sl && sl->empty())
        value = std::vector<std::int64_t>{};
      if (auto* dl = std::get_if<std::vector<double>>(&value); dl && dl->empty()) value = std::vector<std::int64_t>{};
      if (!std::holds_alternative<std::vector<std::int64_t>>(value)) return wrong_type();
      for (auto i : std::get<std::vector<std::int64_t>>(value))
        if (auto p = check_number(spec, double(i))) return p;
      return std::nullopt;
    }
    case ParamType::kStringList: {
      if (auto* dl = std::get_if<std::vector<double>>(&value); dl && dl->empty()) value = std::vector<std::string>{};
      if (auto* il = std::get_if<std::vector<std::int64_t>>(&value); il && il->empty())
        value = std::vector<std::string>{};
      if (!std::holds_alternative<std::vector<std::string>>(value)) return wrong_type();
      if (!spec.choices.empty())
        for (const auto& s : std::get<std::vector<std::string>>(value))
          if (std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end())
            return "element \"" + s + "\" is not " + spec.range_str() + did_you_mean(s, spec.choices);
      return std::nullopt;
    }
  }
  return std::nullopt;
}

}  // namespace skyfix
