#include "skyfix/core/msg/packet.h"

namespace skyfix {

const std::string& Packet::type_name() const {
  static const std::string kEmpty = "<empty>";
  return type_ ? type_->name : kEmpty;
}

void Packet::throw_type_mismatch(const char* wanted) const {
  throw Error("packet at t=" + std::to_string(t_) + " ns holds " + type_name() + ", not " + wanted);
}

}  // namespace skyfix
