#include "skyfix/sensors/io/link_auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/log.h"

namespace skyfix {
namespace fs = std::filesystem;

std::string read_secret_file(const fs::path& file, const char* what) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read the " + what + " file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!bytes.empty() && (bytes.back() == '\n' || bytes.back() == '\r')) bytes.pop_back();
  std::error_code ec;
  const fs::perms p = fs::status(file, ec).permissions();
  if (!ec && (p & (fs::perms::group_read | fs::perms::others_read)) != fs::perms::none)
    SKYFIX_LOG_WARN("{}: the {} can be read by other users (chmod 600 it)", file.string(), what);
  return bytes;
}

LinkKey LinkKey::read(const fs::path& file) {
  std::string bytes = read_secret_file(file, "link key");
  if (bytes.size() < 16)
    throw Error(file.string() + ": a link key needs at least 16 bytes, this one has " + std::to_string(bytes.size()) +
                " (make one with: head -c 32 /dev/urandom | base64 > " + file.filename().string() + ")");
  return LinkKey(std::move(bytes));
}

std::string hmac_sha256(const std::string& key, const std::string& data) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (!HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(data.data()),
            data.size(), out, &n))
    throw Error("HMAC-SHA256 failed (OpenSSL)");
  return std::string(reinterpret_cast<const char*>(out), n);
}

std::string sha256(std::string_view data) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (!EVP_Digest(data.data(), data.size(), out, &n, EVP_sha256(), nullptr)) throw Error("SHA-256 failed (OpenSSL)");
  return std::string(reinterpret_cast<const char*>(out), n);
}

std::string sha256_hex(const std::string& data) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned char c : sha256(data)) {
    s += hex[c >> 4];
    s += hex[c & 15];
  }
  return s;
}

namespace {

template <class T>
void put(std::string& d, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // little-endian, as the rest of the wire format
  d.append(b, sizeof(T));
}

template <class T>
T get(const std::string& d, std::size_t at) {
  T v;
  std::memcpy(&v, d.data() + at, sizeof(T));
  return v;
}

}  // namespace

LinkSigner::LinkSigner(LinkKey key) : key_(std::move(key)) {
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&stream_), sizeof stream_) != 1)
    throw Error("cannot draw a random link stream id (OpenSSL RAND_bytes)");
}

void LinkSigner::sign(std::string& d, std::int64_t now_ns) {
  put(d, stream_);
  put(d, seq_++);
  put(d, now_ns);
  d += hmac_sha256(key_.bytes(), d);
}

const char* to_string(LinkCheck c) {
  switch (c) {
    case LinkCheck::kOk:
      return "ok";
    case LinkCheck::kForged:
      return "forged";
    case LinkCheck::kReplayed:
      return "replayed";
    case LinkCheck::kStale:
      return "stale";
    case LinkCheck::kMalformed:
      return "malformed";
  }
  return "?";
}

LinkCheck LinkVerifier::verify(std::string& d, std::int64_t now_ns) {
  if (d.size() < kLinkTrailerBytes) return LinkCheck::kMalformed;
  const std::size_t body = d.size() - 32;
  const std::string mac = hmac_sha256(key_.bytes(), d.substr(0, body));
  if (CRYPTO_memcmp(mac.data(), d.data() + body, 32) != 0) return LinkCheck::kForged;
  const std::size_t t = body - 20;
  const auto stream = get<std::uint64_t>(d, t);
  const auto seq = get<std::uint32_t>(d, t + 8);
  const auto sent = get<std::int64_t>(d, t + 12);
  if (std::llabs(now_ns - sent) > window_ns_) return LinkCheck::kStale;
  const auto it = next_.find(stream);
  if (it != next_.end() && seq < it->second) return LinkCheck::kReplayed;
  gap_ = it == next_.end() ? 0 : seq - it->second;
  next_[stream] = seq + 1;
  d.resize(t);
  return LinkCheck::kOk;
}

}  // namespace skyfix
