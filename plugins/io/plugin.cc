#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/plugins/io/io_nodes.h"

SKYFIX_PLUGIN(io, "0.1.0", "MIT", "files and links in and out: image folders, CSV logs, test signals, CSV sinks, UDP links, PX4 and ArduPilot logs, flow helpers, the health report",
              skyfix::io::image_folder_type(), skyfix::io::csv_log_type(), skyfix::io::signal_source_type(),
              skyfix::io::csv_sink_type(), skyfix::io::null_sink_type(), skyfix::io::passthrough_type(),
              skyfix::io::tee_type(), skyfix::io::resample_type(), skyfix::io::decimate_type(), skyfix::io::drop_windows_type(), skyfix::io::udp_sink_type(),
              skyfix::io::udp_source_type(), skyfix::io::ulog_source_type(), skyfix::io::dataflash_source_type(),
              skyfix::io::dataset_source_type(), skyfix::io::health_type())
