// MAVLink messages as data: each message skyfix speaks is one table entry (id, name,
// CRC_EXTRA, fields in wire order), and one Message class encodes and decodes them all.
//
//   Message m = Message::make("GPS_INPUT");
//   m.set("lat", 473977420);  m.set("horiz_accuracy", 1.5);  m.set_int("time_usec", t_us);
//   std::string payload = m.payload();                        // full length; framing truncates
//   Message back(*find_message(232), payload);  back.get("lat");
//
// Wire order is MAVLink's: the base fields sorted by type size, largest first (stable), then the
// extension fields in declaration order. The table is written in that order; a unit test
// recomputes each CRC_EXTRA from the table (MAVLink's rule: the message name and every base
// field's type and name, with array lengths) and checks it against the published value, so a
// field typed or ordered wrongly cannot pass. Definitions: the common.xml message set.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace skyfix::mavlink {

enum class FieldType : std::uint8_t { kU8, kI8, kU16, kI16, kU32, kI32, kU64, kI64, kF32, kF64, kChar };
std::size_t size_of(FieldType t);
// The type's name in MAVLink's XML ("uint8_t", "float", "char").
const char* to_string(FieldType t);

struct FieldDef {
  const char* name;
  FieldType type;
  std::uint8_t count = 1;  // array length (1: a scalar)
  bool extension = false;
  // Filled by the table: the byte offset in the payload.
  std::uint16_t offset = 0;
};

struct MessageDef {
  std::uint32_t id;
  const char* name;
  std::uint8_t crc_extra;
  std::vector<FieldDef> fields;  // wire order
  std::size_t length = 0;        // payload bytes with every extension
  std::size_t base_length = 0;   // without the extensions (a MAVLink 1 payload)
  // The field called `name`; throws Error naming the message when it has none.
  const FieldDef& field(std::string_view name) const;
};

// The definition of message `id`, or nullptr when skyfix does not know it.
const MessageDef* find_message(std::uint32_t id);
// By name ("HEARTBEAT"); throws Error when skyfix does not know it.
const MessageDef& message_def(std::string_view name);
// Every known message, by id.
const std::vector<MessageDef>& message_table();
// CRC-16/MCRF4XX (X.25: polynomial 0x1021 reflected, initial 0xFFFF), as MAVLink accumulates it.
std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc);
std::uint16_t crc16(std::string_view bytes, std::uint16_t crc = 0xFFFF);
// CRC_EXTRA computed from a definition's name and base fields (MAVLink's generator's rule).
std::uint8_t compute_crc_extra(const MessageDef& def);

// One message's values, held as its payload bytes (little-endian, as on the wire).
class Message {
 public:
  explicit Message(const MessageDef& def);  // every field zero
  // From a received payload: a MAVLink 2 payload truncated of its trailing zeros, or a
  // MAVLink 1 payload without extensions, is extended with zeros; bytes beyond the known
  // fields (a newer definition's extensions) are ignored.
  Message(const MessageDef& def, std::string_view payload);
  static Message make(std::string_view name) { return Message(message_def(name)); }

  const MessageDef& def() const { return *def_; }
  std::uint32_t id() const { return def_->id; }
  const char* name() const { return def_->name; }

  // Any numeric field as a double (element `i` of an array).
  double get(std::string_view field, int i = 0) const;
  // Integers without rounding (64-bit times).
  std::int64_t get_int(std::string_view field, int i = 0) const;
  std::uint64_t get_uint(std::string_view field, int i = 0) const;
  // A char[] field up to its first NUL.
  std::string text(std::string_view field) const;

  // Integer fields take the value rounded to nearest and clamped to the type's range.
  void set(std::string_view field, double v, int i = 0);
  void set_int(std::string_view field, std::int64_t v, int i = 0);
  void set_uint(std::string_view field, std::uint64_t v, int i = 0);
  void set_text(std::string_view field, std::string_view text);  // truncated to the field

  // The full-length payload (framing truncates it for MAVLink 2).
  const std::string& payload() const { return bytes_; }

 private:
  std::int64_t int_at(const FieldDef& f, int i) const;
  char* at(const FieldDef& f, int i);
  const char* at(const FieldDef& f, int i) const;
  const MessageDef* def_;
  std::string bytes_;
};

}  // namespace skyfix::mavlink
