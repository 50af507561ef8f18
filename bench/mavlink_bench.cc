// MAVLink parsing: packets per second through FrameParser, unsigned and signed (with the
// signature check), on the stand-in autopilot's mix (4 HIGHRES_IMU, 1 ATTITUDE_QUATERNION, half a
// SCALED_PRESSURE, a tenth of a GPS_RAW_INT per 5 ms). scripts/mavlink/parse_bench.mjs times
// node-mavlink's splitter and parser on the same mix; docs/results.md reports both.
//
//   taskset -c 0 build/bin/mavlink_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "skyfix/sensors/io/mavlink_frame.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

namespace {

using namespace skyfix::mavlink;

constexpr std::int64_t kNow = 1'780'000'000'000'000'000;

std::string stream(bool sign, int* packets) {
  Signer signer(SigningKey::from_passphrase("bench"), 1);
  std::string out;
  std::uint8_t seq = 0;
  *packets = 0;
  auto add = [&](const Message& m) {
    out += encode_frame(m, {seq++, 1, 1}, sign ? &signer : nullptr, kNow);
    ++*packets;
  };
  for (int i = 0; i < 20000; ++i) {
    Message imu = Message::make("HIGHRES_IMU");
    imu.set_uint("time_usec", 1'000'000 + i * 1250);
    imu.set("xacc", 0.01 * i), imu.set("zacc", -9.81), imu.set("xgyro", 0.001 * i), imu.set("fields_updated", 0x3f);
    add(imu);
    if (i % 4 == 0) {
      Message a = Message::make("ATTITUDE_QUATERNION");
      a.set("time_boot_ms", i), a.set("q1", 0.9), a.set("q2", 0.1), a.set("q3", 0.3), a.set("q4", 0.2);
      add(a);
    }
    if (i % 8 == 0) {
      Message b = Message::make("SCALED_PRESSURE");
      b.set("time_boot_ms", i), b.set("press_abs", 1000.5 - i * 1e-3);
      add(b);
    }
    if (i % 40 == 0) {
      Message g = Message::make("GPS_RAW_INT");
      g.set_uint("time_usec", 1'000'000 + i * 1250);
      g.set("lat", 470000000 + i), g.set("lon", 90000000 + i), g.set("alt_ellipsoid", 450000), g.set("fix_type", 3);
      add(g);
    }
  }
  return out;
}

void parse(benchmark::State& state, bool sign) {
  int packets = 0;
  const std::string bytes = stream(sign, &packets);
  std::size_t n = 0;
  for (auto _ : state) {
    FrameParser p;
    SignatureChecker c(SigningKey::from_passphrase("bench"));
    for (std::size_t at = 0; at < bytes.size(); at += 4096) {  // as a serial port or TCP delivers
      p.feed(std::string_view(bytes).substr(at, 4096));
      while (auto f = p.next()) {
        if (sign && c.check(*f, kNow)) state.SkipWithError("a signature failed");
        benchmark::DoNotOptimize(Message(*find_message(f->msgid), f->payload));
        ++n;
      }
    }
  }
  state.counters["packets/s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
  state.counters["MB/s"] =
      benchmark::Counter(static_cast<double>(bytes.size()) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}

void BM_ParseUnsigned(benchmark::State& s) { parse(s, false); }
void BM_ParseSigned(benchmark::State& s) { parse(s, true); }
BENCHMARK(BM_ParseUnsigned)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseSigned)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
