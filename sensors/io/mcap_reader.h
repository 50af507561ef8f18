// Reading MCAP files back (the specification: https://mcap.dev/spec), for `skyfix report
// --mcap`: the messages of chosen topics, from the data section's chunks (zstd, lz4 or none),
// CRCs checked. A file cut short (a crash) is read up to its last whole record.
//
//   const auto msgs = read_mcap_messages("run.mcap", {"/fusion/pose"});
//   mcap_topic_to_csv(msgs.at("/fusion/pose"), "fused.csv");  // as csv_sink would have written it
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace skyfix {

struct McapMessage {
  std::uint64_t log_time = 0;
  std::string data;
};

// Every message on `topics` (all topics when empty), by topic, in log-time order. Throws Error
// naming the file when it is not MCAP or a chunk is damaged.
std::map<std::string, std::vector<McapMessage>> read_mcap_messages(const std::filesystem::path& file,
                                                                   const std::set<std::string>& topics = {});

// A topic of skyfix's own JSON messages (core/msg/foxglove.h, message_json) back as the
// csv_sink file of the same port: timestamp_ns, then the fields in order. Returns the rows.
// Throws Error when a message is not a JSON object.
std::size_t mcap_topic_to_csv(const std::vector<McapMessage>& messages, const std::filesystem::path& csv);

}  // namespace skyfix
