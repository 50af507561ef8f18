// The io plugin library: sources that read files, sinks that write them, and flow helpers.
#pragma once

#include "skyfix/core/graph/node_type.h"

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
NodeType dataset_source_type();

}  // namespace skyfix::io
