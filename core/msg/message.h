// Message types: the names and optional operations of everything that flows between nodes.
//
// A message is a plain C++ struct. Declaring it makes it a typed port payload:
//
//   struct Scalar { double value = 0; };
//   template <> struct skyfix::MessageTraits<Scalar> {
//     static constexpr const char* kName = "Scalar";
//     static constexpr const char* kDoc = "one real number";
//     // optional: makes `interpolate` inputs possible (alpha in [0, 1] from a to b)
//     static Scalar interpolate(const Scalar& a, const Scalar& b, double alpha);
//     // optional: makes csv_sink (and other tabular sinks) able to write it
//     static void csv_header(std::vector<std::string>& columns);
//     static void csv_row(const Scalar& m, std::vector<std::string>& cells);
//     // optional: makes links between graphs (udp_sink/udp_source) able to carry it (wire.h)
//     static void serialize(const Scalar& m, WireWriter& w);
//     static Scalar deserialize(WireReader& r);
//     // optional: the csv columns that hold text (recorders type the others as numbers)
//     static constexpr const char* kCsvText = "reason,source";
//     // optional: views in Foxglove's well-known schemas for recorders (foxglove.h)
//     static void foxglove(const Scalar& m, Timestamp t, FoxgloveViews& views);
//   };
//
// Types are identified by name through one registry in skyfix_core, so a type seen from the
// executable and from any plugin library is the same MessageType object, however the
// libraries were loaded (RTLD_LOCAL included).
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/wire.h"

namespace skyfix {
class FoxgloveViews;
}

namespace skyfix {

struct MessageType {
  std::string name;
  std::string doc;
  // Interpolates between two payloads of this type; null when the type is not continuous.
  std::shared_ptr<const void> (*interpolate)(const void* a, const void* b, double alpha) = nullptr;
  // Column names and cells for tabular output; null when the type has no tabular form.
  void (*csv_header)(std::vector<std::string>& columns) = nullptr;
  void (*csv_row)(const void* message, std::vector<std::string>& cells) = nullptr;
  // csv_row appends k rows (k x the columns, each row after the cells already there, which it
  // repeats): a message holding a list, such as Health (MessageTraits::kCsvMultiRow = true).
  bool csv_multi_row = false;
  // The csv columns that hold text, comma-separated (MessageTraits::kCsvText); empty: not said.
  std::string csv_text;
  // Views in Foxglove's schemas for recorders (foxglove.h); null when the type has none.
  void (*foxglove)(const void* message, Timestamp t, FoxgloveViews& views) = nullptr;
  // Binary form for links between graphs (see wire.h); null when the type has none.
  void (*serialize)(const void* message, std::string& out) = nullptr;
  std::shared_ptr<const void> (*deserialize)(const char* data, std::size_t size) = nullptr;
};

// Returns the registered type with proto's name, registering proto first if it is new.
const MessageType* intern_message_type(const MessageType& proto);
const MessageType* find_message_type(std::string_view name);
std::vector<const MessageType*> registered_message_types();

template <class T>
struct MessageTraits;  // specialise for each message type (see above)

namespace detail {
template <class T, class = void>
struct HasInterpolate : std::false_type {};
template <class T>
struct HasInterpolate<T, std::void_t<decltype(MessageTraits<T>::interpolate(std::declval<const T&>(),
                                                                             std::declval<const T&>(), 0.0))>>
    : std::true_type {};
template <class T, class = void>
struct HasCsv : std::false_type {};
template <class T>
struct HasCsv<T, std::void_t<decltype(MessageTraits<T>::csv_row(std::declval<const T&>(),
                                                                std::declval<std::vector<std::string>&>()))>>
    : std::true_type {};

template <class T, class = void>
struct HasCsvMultiRow : std::false_type {};
template <class T>
struct HasCsvMultiRow<T, std::void_t<decltype(MessageTraits<T>::kCsvMultiRow)>>
    : std::integral_constant<bool, MessageTraits<T>::kCsvMultiRow> {};

template <class T, class = void>
struct HasCsvText : std::false_type {};
template <class T>
struct HasCsvText<T, std::void_t<decltype(MessageTraits<T>::kCsvText)>> : std::true_type {};

template <class T, class = void>
struct HasFoxglove : std::false_type {};
template <class T>
struct HasFoxglove<T, std::void_t<decltype(MessageTraits<T>::foxglove(std::declval<const T&>(), Timestamp{},
                                                                       std::declval<FoxgloveViews&>()))>>
    : std::true_type {};

template <class T, class = void>
struct HasWire : std::false_type {};
template <class T>
struct HasWire<T, std::void_t<decltype(MessageTraits<T>::deserialize(std::declval<WireReader&>()))>>
    : std::true_type {};

template <class T>
MessageType make_message_type() {
  MessageType m;
  m.name = MessageTraits<T>::kName;
  m.doc = MessageTraits<T>::kDoc;
  if constexpr (HasInterpolate<T>::value) {
    m.interpolate = [](const void* a, const void* b, double alpha) -> std::shared_ptr<const void> {
      return std::make_shared<const T>(
          MessageTraits<T>::interpolate(*static_cast<const T*>(a), *static_cast<const T*>(b), alpha));
    };
  }
  if constexpr (HasCsv<T>::value) {
    m.csv_header = &MessageTraits<T>::csv_header;
    m.csv_row = [](const void* msg, std::vector<std::string>& cells) {
      MessageTraits<T>::csv_row(*static_cast<const T*>(msg), cells);
    };
    m.csv_multi_row = HasCsvMultiRow<T>::value;
    if constexpr (HasCsvText<T>::value) m.csv_text = MessageTraits<T>::kCsvText;
  }
  if constexpr (HasFoxglove<T>::value) {
    m.foxglove = [](const void* msg, Timestamp t, FoxgloveViews& v) {
      MessageTraits<T>::foxglove(*static_cast<const T*>(msg), t, v);
    };
  }
  if constexpr (HasWire<T>::value) {
    m.serialize = [](const void* msg, std::string& out) {
      WireWriter w(out);
      MessageTraits<T>::serialize(*static_cast<const T*>(msg), w);
    };
    m.deserialize = [](const char* data, std::size_t size) -> std::shared_ptr<const void> {
      WireReader r(data, size);
      return std::make_shared<const T>(MessageTraits<T>::deserialize(r));
    };
  }
  return m;
}
}  // namespace detail

// The registered MessageType of T (registered on first use).
template <class T>
const MessageType* message_type() {
  static const MessageType* type = intern_message_type(detail::make_message_type<T>());
  return type;
}

// A stable, deterministic text form of a double for tabular output: the shortest form that
// reads back to the same value; empty for NaN (a missing value).
std::string format_number(double v);

}  // namespace skyfix
