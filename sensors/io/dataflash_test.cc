// The DataFlash reader on a real ArduPilot log against pymavlink's own text dump of it (test/data/
// dataflash/README.md): every IMU, BARO, GPS and ATT record, field by field, and the GPS time.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/time.h"
#include "skyfix/sensors/gnss/gnss_track.h"
#include "skyfix/sensors/io/dataflash.h"

namespace skyfix {
namespace {

const std::filesystem::path kLog = std::filesystem::path(SKYFIX_SOURCE_DIR) / "test/data/dataflash/pymavlink-test.BIN";

// pymavlink's dump: "2017-10-29 12:47:13.00: GPS {TimeUS : 81855471, Status : 3, ...}".
struct DumpRecord {
  std::string time;
  std::map<std::string, std::string> fields;
};
std::map<std::string, std::vector<DumpRecord>> read_dump() {
  std::ifstream in(kLog.string() + ".dumped");
  std::map<std::string, std::vector<DumpRecord>> out;
  const std::regex line(R"(^(\S+ \S+): (\w+) \{(.*)\}$)");
  std::string s;
  while (std::getline(in, s)) {
    std::smatch m;
    if (!std::regex_match(s, m, line)) continue;
    DumpRecord r;
    r.time = m[1];
    std::stringstream fields(m[3].str());
    std::string kv;
    while (std::getline(fields, kv, ',')) {
      const std::size_t c = kv.find(" : ");
      if (c == std::string::npos) continue;
      r.fields[kv.substr(kv.find_first_not_of(' '), c - kv.find_first_not_of(' '))] = kv.substr(c + 3);
    }
    out[m[2]].push_back(r);
  }
  return out;
}

TEST(DataFlash, ARealArduPilotLogReadsAsPymavlinkDumpsIt) {
  const DataFlash log = DataFlash::read(kLog);
  const auto dump = read_dump();
  EXPECT_GT(log.truncated_at(), 0u) << "the file is cut at 64 KiB inside a record";
  for (const char* name : {"IMU", "IMU2", "BARO", "GPS", "ATT"}) {
    const DataFlash::Type* t = log.type(name);
    ASSERT_NE(t, nullptr) << name;
    const auto& records = dump.at(name);
    ASSERT_EQ(t->size(), records.size()) << name;
    for (std::size_t i = 0; i < records.size(); ++i)
      for (const auto& [field, text] : records[i].fields) {
        if (!t->has(field)) ADD_FAILURE() << name << " has no " << field;
        const double want = std::stod(text);
        EXPECT_NEAR(t->value(i, field), want, 1e-9 * (1 + std::abs(want))) << name << "[" << i << "]." << field;
      }
  }
  const DataFlash::Type* gps = log.type("GPS");
  EXPECT_EQ(gps->time_us(0), 81855471u);
  EXPECT_NEAR(gps->value(0, "Lat"), -35.3626277, 1e-9) << "'L' is in 1e-7 degrees";
  // UTC from the GPS week time: GWk 1973, GMS 6448000 at TimeUS 81855471 (core/base/time_test.cc).
  ASSERT_TRUE(log.utc_offset_ns());
  EXPECT_NEAR(static_cast<double>(*log.utc_offset_ns() + 81855471000LL - utc_ns(2017, 10, 29, 1, 47, 10)) * 1e-9, 0, 0.02)
      << "the median over the fixes: within the receiver's 20 ms of latency jitter";
  ASSERT_FALSE(log.messages().empty());
  EXPECT_EQ(log.messages().front(), "ArduPlane V3.8.2-dev (8178ab40)");
}

TEST(DataFlash, ALogIsAGnssTrackForGeoref) {
  const GnssTrack track = read_gnss_track(kLog);  // by its extension
  ASSERT_EQ(track.samples.size(), 5u);
  EXPECT_EQ(track.samples[0].t_ns, utc_ns(2017, 10, 29, 1, 47, 10)) << "GWk 1973, GMS 6448000";
  EXPECT_EQ(track.samples[1].t_ns - track.samples[0].t_ns, 200'000'000) << "5 Hz";
  EXPECT_NEAR(track.samples[0].pos.lat_deg, -35.3626277, 1e-9);
  EXPECT_NEAR(track.samples[0].pos.alt_m, 588.82, 1e-4);
  ASSERT_TRUE(track.samples[0].q_world_body && track.samples[0].vel_enu);
  EXPECT_NEAR(track.samples[0].vel_enu->norm(), std::hypot(0.2, 0.35), 1e-6) << "Spd 0.2, VZ 0.35";
  EXPECT_THROW(read_dataflash_exposures(kLog), Error) << "this log has no CAM or TRIG";
}

TEST(DataFlash, NotALogAndABrokenFormatAreErrorsNamingTheFile) {
  EXPECT_THROW(DataFlash::parse({'h', 'e', 'l', 'l', 'o'}, "x.bin"), Error);
  std::vector<std::uint8_t> b = {0xA3, 0x95, 128, 130, 3 + 4, 'T', 'E', 'S', 'T'};
  b.resize(3 + 86, 0);
  b[3 + 6] = 'Q';  // format "Q" (8 bytes) for a length of 4 and no column names
  try {
    DataFlash::parse(b, "x.bin");
    ADD_FAILURE() << "a bad FMT passed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.bin: offset 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyfix
