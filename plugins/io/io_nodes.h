// The io plugin library: sources that read files, sinks that write them, and flow helpers.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/graph/bad_input.h"
#include "skyfix/core/graph/node_type.h"
#include "skyfix/sensors/io/csv.h"

namespace skyfix::io {

NodeType image_folder_type();
NodeType csv_log_type();
NodeType signal_source_type();
NodeType csv_sink_type();
NodeType null_sink_type();
NodeType passthrough_type();
NodeType tee_type();
NodeType resample_type();
NodeType decimate_type();
NodeType drop_windows_type();
NodeType udp_sink_type();
NodeType udp_source_type();
NodeType ulog_source_type();
NodeType dataflash_source_type();
NodeType dataset_source_type();
NodeType health_type();

// The cells `cols` of row r of a sensor log, for the output `output`: true when `v` holds them
// all. False when one is empty (no sample in this row), and then also reported to `bad` when a
// cell is not a number ("row does not parse") or NaN/Inf ("non-finite value").
bool sensor_cells(const CsvTable& t, std::size_t r, const std::vector<int>& cols, const std::string& output,
                  BadInputLog& bad, std::vector<double>& v);
// Reports each line CsvTable::read(..., lenient) left out as "row does not parse".
void report_bad_lines(const CsvTable& t, BadInputLog& bad);

}  // namespace skyfix::io
