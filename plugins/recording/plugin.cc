#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/plugins/recording/recording_nodes.h"

SKYFIX_PLUGIN(recording, "0.1.0", "MIT", "recordings and live views for Foxglove: MCAP files and the Foxglove WebSocket protocol",
              skyfix::recording::mcap_sink_type(), skyfix::recording::foxglove_server_type())
