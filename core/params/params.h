// Parameters: typed, documented, range-checked settings of a node, from one field list.
//
// Each plugin's TOML table maps onto one options struct. Defaults are written inline, and a
// static declare() lists the fields once; validation, binding and `skyfix describe` all read
// that one list, so docs, checks and defaults cannot disagree (the Ceres/COLMAP habit):
//
//   struct SiftOptions {
//     int n_features = 2000;
//     double contrast_threshold = 0.04;
//     std::string norm = "l2";
//     static void declare(skyfix::Schema<SiftOptions>& s) {
//       s.param("n_features", &SiftOptions::n_features).range(1, 100000).doc("features to keep per image");
//       s.param("contrast_threshold", &SiftOptions::contrast_threshold).min(0).doc("DoG contrast threshold");
//       s.param("norm", &SiftOptions::norm).choices({"l2", "rootsift"}).doc("descriptor normalisation");
//     }
//     // optional: checks that involve more than one field
//     void validate(std::vector<std::string>& problems) const;
//   };
//
// A field without a default that users must set is marked .required().
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

enum class ParamType { kBool, kInt, kDouble, kString, kPath, kDoubleList, kIntList, kStringList };
const char* to_string(ParamType t);

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                                std::vector<std::int64_t>, std::vector<std::string>>;
// TOML-like text of a value: 3, 0.5, true, "text", [1, 2].
std::string format_value(const ParamValue& v);

// What a path parameter names, for `skyfix validate`'s file checks (core/graph/file_checks.h).
enum class PathUse { kNone, kReadFile, kReadDir, kRead, kWriteFile, kWriteDir };
const char* to_string(PathUse u);  // "", "input file", "input folder", "input", "output file", "output folder"

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kString;
  std::string doc;
  std::string unit;                         // "m", "deg", "Hz", ... or empty
  std::optional<ParamValue> default_value;  // nullopt: required
  std::optional<double> min, max;           // inclusive bounds for numbers (each element of a list)
  std::vector<std::string> choices;         // allowed values of a string
  // Outputs made with different values of this parameter can still be compared with each other:
  // it changes how many or which items a node finds (a feature count, a detector threshold),
  // not what an item means (a descriptor's form). A map and its frames may differ in it.
  bool interchangeable = false;
  PathUse path_use = PathUse::kNone;        // path parameters: read or written, file or folder
  std::string range_str() const;            // "[1, 100000]", ">= 0", "one of l2, rootsift" or ""
};

// Checks `value` against `spec`; converts an integer to a double where the spec wants a
// double. Returns the problem in words, or nullopt when the value is acceptable.
std::optional<std::string> check_param_value(const ParamSpec& spec, ParamValue& value);

// A parameter value as configured, with where it was written and the directory that
// relative paths resolve against.
struct ConfiguredParam {
  ParamValue value;
  SourceLocation where;
  std::filesystem::path base_dir;
};
using ParamMap = std::map<std::string, ConfiguredParam>;

// A path parameter's value as the node gets it: relative paths resolve against the directory
// of the file that set it (or the shell's, for --set).
inline std::filesystem::path resolve_path(const ConfiguredParam& p) {
  std::filesystem::path v = std::get<std::string>(p.value);
  return (v.empty() || v.is_absolute() || p.base_dir.empty()) ? v : (p.base_dir / v).lexically_normal();
}

namespace detail {
template <class M> struct ParamTypeOf;
template <> struct ParamTypeOf<bool> { static constexpr ParamType kType = ParamType::kBool; };
template <> struct ParamTypeOf<int> { static constexpr ParamType kType = ParamType::kInt; };
template <> struct ParamTypeOf<std::int64_t> { static constexpr ParamType kType = ParamType::kInt; };
template <> struct ParamTypeOf<double> { static constexpr ParamType kType = ParamType::kDouble; };
template <> struct ParamTypeOf<std::string> { static constexpr ParamType kType = ParamType::kString; };
template <> struct ParamTypeOf<std::filesystem::path> { static constexpr ParamType kType = ParamType::kPath; };
template <> struct ParamTypeOf<std::vector<double>> { static constexpr ParamType kType = ParamType::kDoubleList; };
template <> struct ParamTypeOf<std::vector<int>> { static constexpr ParamType kType = ParamType::kIntList; };
template <> struct ParamTypeOf<std::vector<std::int64_t>> { static constexpr ParamType kType = ParamType::kIntList; };
template <> struct ParamTypeOf<std::vector<std::string>> { static constexpr ParamType kType = ParamType::kStringList; };

template <class M>
ParamValue to_param_value(const M& m) {
  if constexpr (std::is_same_v<M, int>) return std::int64_t{m};
  else if constexpr (std::is_same_v<M, std::filesystem::path>) return m.string();
  else if constexpr (std::is_same_v<M, std::vector<int>>) return std::vector<std::int64_t>(m.begin(), m.end());
  else return m;
}
// `value` has passed check_param_value, so its alternative matches the field.
template <class M>
void from_param_value(const ConfiguredParam& p, M& m) {
  if constexpr (std::is_same_v<M, int>) m = static_cast<int>(std::get<std::int64_t>(p.value));
  else if constexpr (std::is_same_v<M, std::filesystem::path>) m = resolve_path(p);
  else if constexpr (std::is_same_v<M, std::vector<int>>) {
    const auto& v = std::get<std::vector<std::int64_t>>(p.value);
    m.assign(v.begin(), v.end());
  } else m = std::get<M>(p.value);
}

template <class T, class = void>
struct HasValidate : std::false_type {};
template <class T>
struct HasValidate<T, std::void_t<decltype(std::declval<const T&>().validate(std::declval<std::vector<std::string>&>()))>>
    : std::true_type {};
}  // namespace detail

// The field list of an options struct O. Built once by O::declare().
template <class O>
class Schema {
 public:
  class Field {
   public:
    Field& doc(std::string d) { spec_->doc = std::move(d); return *this; }
    Field& unit(std::string u) { spec_->unit = std::move(u); return *this; }
    Field& min(double v) { spec_->min = v; return *this; }
    Field& max(double v) { spec_->max = v; return *this; }
    Field& range(double lo, double hi) { spec_->min = lo; spec_->max = hi; return *this; }
    Field& choices(std::vector<std::string> c) { spec_->choices = std::move(c); return *this; }
    Field& required() { spec_->default_value.reset(); return *this; }
    Field& interchangeable() { spec_->interchangeable = true; return *this; }
    // Path parameters: what the path names, checked by `skyfix validate` before a run.
    Field& reads_file() { spec_->path_use = PathUse::kReadFile; return *this; }
    Field& reads_dir() { spec_->path_use = PathUse::kReadDir; return *this; }
    Field& reads() { spec_->path_use = PathUse::kRead; return *this; }  // a file or a folder
    Field& writes_file() { spec_->path_use = PathUse::kWriteFile; return *this; }
    Field& writes_dir() { spec_->path_use = PathUse::kWriteDir; return *this; }

   private:
    friend class Schema;
    explicit Field(ParamSpec* spec) : spec_(spec) {}
    ParamSpec* spec_;
  };

  template <class M>
  Field param(std::string name, M O::*member) {
    ParamSpec spec;
    spec.name = std::move(name);
    spec.type = detail::ParamTypeOf<M>::kType;
    spec.default_value = detail::to_param_value(O{}.*member);
    auto& e = entries_.emplace_back(Entry{std::make_unique<ParamSpec>(std::move(spec)), nullptr});
    e.set = [member](O& o, const ConfiguredParam& p) { detail::from_param_value(p, o.*member); };
    return Field(e.spec.get());
  }

  std::vector<ParamSpec> specs() const {
    std::vector<ParamSpec> out;
    for (const auto& e : entries_) out.push_back(*e.spec);
    return out;
  }

  // Options from defaults plus `values` (already checked against specs()).
  O bind(const ParamMap& values) const {
    O o{};
    for (const auto& e : entries_) {
      auto it = values.find(e.spec->name);
      if (it != values.end()) e.set(o, it->second);
    }
    return o;
  }

  static const Schema& get() {
    static const Schema s = [] {
      Schema schema;
      O::declare(schema);
      return schema;
    }();
    return s;
  }

 private:
  struct Entry {
    std::unique_ptr<ParamSpec> spec;
    std::function<void(O&, const ConfiguredParam&)> set;
  };
  std::vector<Entry> entries_;
};

// Cross-field problems of options bound from `values`; empty when O has no validate().
template <class O>
std::vector<std::string> validate_options(const O& o) {
  std::vector<std::string> problems;
  if constexpr (detail::HasValidate<O>::value) o.validate(problems);
  return problems;
}

// Problems an options struct finds in the files it names (a raster that does not open, a CSV
// without the columns asked for), from its optional `void check_files(FileProblems&) const`.
// Called by `skyfix validate` after every path parameter passed its PathUse check.
struct FileProblems {
  struct Item {
    std::string param;    // the parameter whose file has the problem (its line is reported)
    std::string message;
  };
  std::vector<Item> items;
  void add(std::string param, std::string message) { items.push_back({std::move(param), std::move(message)}); }
};

namespace detail {
template <class T, class = void>
struct HasCheckFiles : std::false_type {};
template <class T>
struct HasCheckFiles<T, std::void_t<decltype(std::declval<const T&>().check_files(std::declval<FileProblems&>()))>>
    : std::true_type {};
}  // namespace detail

template <class O>
FileProblems check_option_files(const O& o) {
  FileProblems p;
  if constexpr (detail::HasCheckFiles<O>::value) o.check_files(p);
  return p;
}

// For nodes that take no parameters.
struct NoOptions {
  static void declare(Schema<NoOptions>&) {}
};

}  // namespace skyfix
