#include "skyfix/sensors/io/mavlink_messages.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "skyfix/core/base/bytes.h"
#include "skyfix/core/base/diagnostics.h"

namespace skyfix::mavlink {
namespace {

using T = FieldType;
constexpr bool kExt = true;

// The messages skyfix reads or sends (common.xml), fields in wire order.
std::vector<MessageDef> build_table() {
  std::vector<MessageDef> t = {
      {0, "HEARTBEAT", 50,
       {{"custom_mode", T::kU32}, {"type", T::kU8}, {"autopilot", T::kU8}, {"base_mode", T::kU8},
        {"system_status", T::kU8}, {"mavlink_version", T::kU8}}},
      {2, "SYSTEM_TIME", 137, {{"time_unix_usec", T::kU64}, {"time_boot_ms", T::kU32}}},
      {24, "GPS_RAW_INT", 24,
       {{"time_usec", T::kU64}, {"lat", T::kI32}, {"lon", T::kI32}, {"alt", T::kI32}, {"eph", T::kU16},
        {"epv", T::kU16}, {"vel", T::kU16}, {"cog", T::kU16}, {"fix_type", T::kU8}, {"satellites_visible", T::kU8},
        {"alt_ellipsoid", T::kI32, 1, kExt}, {"h_acc", T::kU32, 1, kExt}, {"v_acc", T::kU32, 1, kExt},
        {"vel_acc", T::kU32, 1, kExt}, {"hdg_acc", T::kU32, 1, kExt}, {"yaw", T::kU16, 1, kExt}}},
      {26, "SCALED_IMU", 170,
       {{"time_boot_ms", T::kU32}, {"xacc", T::kI16}, {"yacc", T::kI16}, {"zacc", T::kI16}, {"xgyro", T::kI16},
        {"ygyro", T::kI16}, {"zgyro", T::kI16}, {"xmag", T::kI16}, {"ymag", T::kI16}, {"zmag", T::kI16},
        {"temperature", T::kI16, 1, kExt}}},
      {27, "RAW_IMU", 144,
       {{"time_usec", T::kU64}, {"xacc", T::kI16}, {"yacc", T::kI16}, {"zacc", T::kI16}, {"xgyro", T::kI16},
        {"ygyro", T::kI16}, {"zgyro", T::kI16}, {"xmag", T::kI16}, {"ymag", T::kI16}, {"zmag", T::kI16},
        {"id", T::kU8, 1, kExt}, {"temperature", T::kI16, 1, kExt}}},
      {29, "SCALED_PRESSURE", 115,
       {{"time_boot_ms", T::kU32}, {"press_abs", T::kF32}, {"press_diff", T::kF32}, {"temperature", T::kI16},
        {"temperature_press_diff", T::kI16, 1, kExt}}},
      {30, "ATTITUDE", 39,
       {{"time_boot_ms", T::kU32}, {"roll", T::kF32}, {"pitch", T::kF32}, {"yaw", T::kF32}, {"rollspeed", T::kF32},
        {"pitchspeed", T::kF32}, {"yawspeed", T::kF32}}},
      {31, "ATTITUDE_QUATERNION", 246,
       {{"time_boot_ms", T::kU32}, {"q1", T::kF32}, {"q2", T::kF32}, {"q3", T::kF32}, {"q4", T::kF32},
        {"rollspeed", T::kF32}, {"pitchspeed", T::kF32}, {"yawspeed", T::kF32},
        {"repr_offset_q", T::kF32, 4, kExt}}},
      {33, "GLOBAL_POSITION_INT", 104,
       {{"time_boot_ms", T::kU32}, {"lat", T::kI32}, {"lon", T::kI32}, {"alt", T::kI32}, {"relative_alt", T::kI32},
        {"vx", T::kI16}, {"vy", T::kI16}, {"vz", T::kI16}, {"hdg", T::kU16}}},
      {48, "SET_GPS_GLOBAL_ORIGIN", 41,
       {{"latitude", T::kI32}, {"longitude", T::kI32}, {"altitude", T::kI32}, {"target_system", T::kU8},
        {"time_usec", T::kU64, 1, kExt}}},
      {76, "COMMAND_LONG", 152,
       {{"param1", T::kF32}, {"param2", T::kF32}, {"param3", T::kF32}, {"param4", T::kF32}, {"param5", T::kF32},
        {"param6", T::kF32}, {"param7", T::kF32}, {"command", T::kU16}, {"target_system", T::kU8},
        {"target_component", T::kU8}, {"confirmation", T::kU8}}},
      {77, "COMMAND_ACK", 143,
       {{"command", T::kU16}, {"result", T::kU8}, {"progress", T::kU8, 1, kExt}, {"result_param2", T::kI32, 1, kExt},
        {"target_system", T::kU8, 1, kExt}, {"target_component", T::kU8, 1, kExt}}},
      {102, "VISION_POSITION_ESTIMATE", 158,
       {{"usec", T::kU64}, {"x", T::kF32}, {"y", T::kF32}, {"z", T::kF32}, {"roll", T::kF32}, {"pitch", T::kF32},
        {"yaw", T::kF32}, {"covariance", T::kF32, 21, kExt}, {"reset_counter", T::kU8, 1, kExt}}},
      {105, "HIGHRES_IMU", 93,
       {{"time_usec", T::kU64}, {"xacc", T::kF32}, {"yacc", T::kF32}, {"zacc", T::kF32}, {"xgyro", T::kF32},
        {"ygyro", T::kF32}, {"zgyro", T::kF32}, {"xmag", T::kF32}, {"ymag", T::kF32}, {"zmag", T::kF32},
        {"abs_pressure", T::kF32}, {"diff_pressure", T::kF32}, {"pressure_alt", T::kF32}, {"temperature", T::kF32},
        {"fields_updated", T::kU16}, {"id", T::kU8, 1, kExt}}},
      {111, "TIMESYNC", 34,
       {{"tc1", T::kI64}, {"ts1", T::kI64}, {"target_system", T::kU8, 1, kExt},
        {"target_component", T::kU8, 1, kExt}}},
      {232, "GPS_INPUT", 151,
       {{"time_usec", T::kU64}, {"time_week_ms", T::kU32}, {"lat", T::kI32}, {"lon", T::kI32}, {"alt", T::kF32},
        {"hdop", T::kF32}, {"vdop", T::kF32}, {"vn", T::kF32}, {"ve", T::kF32}, {"vd", T::kF32},
        {"speed_accuracy", T::kF32}, {"horiz_accuracy", T::kF32}, {"vert_accuracy", T::kF32},
        {"ignore_flags", T::kU16}, {"time_week", T::kU16}, {"gps_id", T::kU8}, {"fix_type", T::kU8},
        {"satellites_visible", T::kU8}, {"yaw", T::kU16, 1, kExt}}},
      {253, "STATUSTEXT", 83,
       {{"severity", T::kU8}, {"text", T::kChar, 50}, {"id", T::kU16, 1, kExt}, {"chunk_seq", T::kU8, 1, kExt}}},
      {331, "ODOMETRY", 91,
       {{"time_usec", T::kU64}, {"x", T::kF32}, {"y", T::kF32}, {"z", T::kF32}, {"q", T::kF32, 4},
        {"vx", T::kF32}, {"vy", T::kF32}, {"vz", T::kF32}, {"rollspeed", T::kF32}, {"pitchspeed", T::kF32},
        {"yawspeed", T::kF32}, {"pose_covariance", T::kF32, 21}, {"velocity_covariance", T::kF32, 21},
        {"frame_id", T::kU8}, {"child_frame_id", T::kU8}, {"reset_counter", T::kU8, 1, kExt},
        {"estimator_type", T::kU8, 1, kExt}, {"quality", T::kI8, 1, kExt}}},
  };
  for (MessageDef& d : t) {
    std::size_t off = 0;
    for (FieldDef& f : d.fields) {
      f.offset = static_cast<std::uint16_t>(off);
      off += size_of(f.type) * f.count;
      if (!f.extension) d.base_length = off;
    }
    d.length = off;
  }
  return t;
}

template <class V>
V clamp_round(double v) {
  if (std::isnan(v)) return 0;
  const double lo = static_cast<double>(std::numeric_limits<V>::lowest());
  const double hi = static_cast<double>(std::numeric_limits<V>::max());
  return static_cast<V>(std::clamp(std::round(v), lo, hi));
}

}  // namespace

std::size_t size_of(FieldType t) {
  switch (t) {
    case T::kU8: case T::kI8: case T::kChar: return 1;
    case T::kU16: case T::kI16: return 2;
    case T::kU32: case T::kI32: case T::kF32: return 4;
    case T::kU64: case T::kI64: case T::kF64: return 8;
  }
  return 0;
}

const char* to_string(FieldType t) {
  switch (t) {
    case T::kU8: return "uint8_t";
    case T::kI8: return "int8_t";
    case T::kU16: return "uint16_t";
    case T::kI16: return "int16_t";
    case T::kU32: return "uint32_t";
    case T::kI32: return "int32_t";
    case T::kU64: return "uint64_t";
    case T::kI64: return "int64_t";
    case T::kF32: return "float";
    case T::kF64: return "double";
    case T::kChar: return "char";
  }
  return "?";
}

const FieldDef& MessageDef::field(std::string_view n) const {
  for (const FieldDef& f : fields)
    if (n == f.name) return f;
  throw Error(std::string("MAVLink message ") + name + " has no field '" + std::string(n) + "'");
}

const std::vector<MessageDef>& message_table() {
  static const std::vector<MessageDef> table = build_table();
  return table;
}

const MessageDef* find_message(std::uint32_t id) {
  for (const MessageDef& d : message_table())
    if (d.id == id) return &d;
  return nullptr;
}

const MessageDef& message_def(std::string_view name) {
  for (const MessageDef& d : message_table())
    if (name == d.name) return d;
  throw Error("skyfix does not know the MAVLink message '" + std::string(name) + "'");
}

std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = byte ^ static_cast<std::uint8_t>(crc & 0xFF);
  tmp ^= static_cast<std::uint8_t>(tmp << 4);
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

std::uint16_t crc16(std::string_view bytes, std::uint16_t crc) {
  for (char c : bytes) crc = crc_accumulate(static_cast<std::uint8_t>(c), crc);
  return crc;
}

std::uint8_t compute_crc_extra(const MessageDef& def) {
  std::uint16_t crc = 0xFFFF;
  auto add_text = [&crc](const char* s) {
    for (; *s; ++s) crc = crc_accumulate(static_cast<std::uint8_t>(*s), crc);
    crc = crc_accumulate(' ', crc);
  };
  add_text(def.name);
  for (const FieldDef& f : def.fields) {
    if (f.extension) continue;
    add_text(to_string(f.type));
    add_text(f.name);
    if (f.count > 1) crc = crc_accumulate(f.count, crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

Message::Message(const MessageDef& def) : def_(&def), bytes_(def.length, '\0') {}

Message::Message(const MessageDef& def, std::string_view payload) : Message(def) {
  std::memcpy(bytes_.data(), payload.data(), std::min(payload.size(), bytes_.size()));
}

char* Message::at(const FieldDef& f, int i) {
  if (i < 0 || i >= f.count)
    throw Error(std::string("MAVLink ") + def_->name + "." + f.name + ": index " + std::to_string(i) +
                " outside its " + std::to_string(int(f.count)) + " elements");
  return bytes_.data() + f.offset + i * size_of(f.type);
}
const char* Message::at(const FieldDef& f, int i) const { return const_cast<Message*>(this)->at(f, i); }

double Message::get(std::string_view name, int i) const {
  const FieldDef& f = def_->field(name);
  const char* p = at(f, i);
  switch (f.type) {
    case T::kF32: return load_le<float>(p);
    case T::kF64: return load_le<double>(p);
    case T::kU64: return static_cast<double>(load_le<std::uint64_t>(p));
    default: return static_cast<double>(int_at(f, i));
  }
}

std::int64_t Message::get_int(std::string_view name, int i) const { return int_at(def_->field(name), i); }

std::int64_t Message::int_at(const FieldDef& f, int i) const {
  const char* p = at(f, i);
  switch (f.type) {
    case T::kU8: case T::kChar: return load_le<std::uint8_t>(p);
    case T::kI8: return load_le<std::int8_t>(p);
    case T::kU16: return load_le<std::uint16_t>(p);
    case T::kI16: return load_le<std::int16_t>(p);
    case T::kU32: return load_le<std::uint32_t>(p);
    case T::kI32: return load_le<std::int32_t>(p);
    case T::kU64: return static_cast<std::int64_t>(load_le<std::uint64_t>(p));
    case T::kI64: return load_le<std::int64_t>(p);
    case T::kF32: return static_cast<std::int64_t>(load_le<float>(p));
    case T::kF64: return static_cast<std::int64_t>(load_le<double>(p));
  }
  return 0;
}

std::uint64_t Message::get_uint(std::string_view name, int i) const {
  const FieldDef& f = def_->field(name);
  if (f.type == T::kU64) return load_le<std::uint64_t>(at(f, i));
  return static_cast<std::uint64_t>(int_at(f, i));
}

std::string Message::text(std::string_view name) const {
  const FieldDef& f = def_->field(name);
  const char* p = at(f, 0);
  return std::string(p, strnlen(p, f.count));
}

void Message::set(std::string_view name, double v, int i) {
  const FieldDef& f = def_->field(name);
  char* p = at(f, i);
  switch (f.type) {
    case T::kU8: case T::kChar: store_le(p, clamp_round<std::uint8_t>(v)); break;
    case T::kI8: store_le(p, clamp_round<std::int8_t>(v)); break;
    case T::kU16: store_le(p, clamp_round<std::uint16_t>(v)); break;
    case T::kI16: store_le(p, clamp_round<std::int16_t>(v)); break;
    case T::kU32: store_le(p, clamp_round<std::uint32_t>(v)); break;
    case T::kI32: store_le(p, clamp_round<std::int32_t>(v)); break;
    case T::kU64: store_le(p, clamp_round<std::uint64_t>(v)); break;
    case T::kI64: store_le(p, clamp_round<std::int64_t>(v)); break;
    case T::kF32: store_le(p, static_cast<float>(v)); break;
    case T::kF64: store_le(p, v); break;
  }
}

void Message::set_int(std::string_view name, std::int64_t v, int i) {
  const FieldDef& f = def_->field(name);
  if (f.type == T::kI64 || f.type == T::kU64) return store_le(at(f, i), v);
  set(name, static_cast<double>(v), i);
}

void Message::set_uint(std::string_view name, std::uint64_t v, int i) {
  const FieldDef& f = def_->field(name);
  if (f.type == T::kI64 || f.type == T::kU64) return store_le(at(f, i), v);
  set(name, static_cast<double>(v), i);
}

void Message::set_text(std::string_view name, std::string_view text) {
  const FieldDef& f = def_->field(name);
  char* p = at(f, 0);
  std::memset(p, 0, f.count);
  std::memcpy(p, text.data(), std::min<std::size_t>(text.size(), f.count));
}

}  // namespace skyfix::mavlink
