// Packet: an immutable, shared, typed payload with a timestamp.
//
//   Packet p = Packet::make(t_ns, Scalar{1.5});
//   const Scalar& s = p.get<Scalar>();      // throws skyfix::Error on a type mismatch
//   Packet q = p;                           // shares the payload: an image is never copied
//
// Packets are cheap to copy (a shared_ptr and two words) and safe to read from any thread.
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {

class Packet {
 public:
  Packet() = default;
  Packet(Timestamp t, const MessageType* type, std::shared_ptr<const void> data)
      : t_(t), type_(type), data_(std::move(data)) {}

  template <class T>
  static Packet make(Timestamp t, T value) {
    using V = std::decay_t<T>;
    return Packet(t, message_type<V>(), std::make_shared<const V>(std::move(value)));
  }

  bool empty() const { return data_ == nullptr; }
  explicit operator bool() const { return !empty(); }
  Timestamp timestamp() const { return t_; }
  const MessageType* type() const { return type_; }
  const std::string& type_name() const;
  const void* data() const { return data_.get(); }
  const std::shared_ptr<const void>& shared_data() const { return data_; }

  template <class T>
  bool is() const {
    return type_ == message_type<T>();
  }
  template <class T>
  const T* get_if() const {
    return is<T>() ? static_cast<const T*>(data_.get()) : nullptr;
  }
  template <class T>
  const T& get() const {
    if (const T* p = get_if<T>()) return *p;
    throw_type_mismatch(MessageTraits<T>::kName);
  }

  // The same payload at another timestamp.
  Packet at(Timestamp t) const { return Packet(t, type_, data_); }

 private:
  [[noreturn]] void throw_type_mismatch(const char* wanted) const;

  Timestamp t_ = 0;
  const MessageType* type_ = nullptr;
  std::shared_ptr<const void> data_;
};

}  // namespace skyfix
