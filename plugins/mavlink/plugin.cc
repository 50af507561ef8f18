#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/plugins/mavlink/mavlink_nodes.h"

SKYFIX_PLUGIN(mavlink, "0.1.0", "MIT", "the autopilot link: sensors in and the estimate out over MAVLink (ArduPilot, PX4)",
              skyfix::mavlink::mavlink_source_type(), skyfix::mavlink::mavlink_sink_type())
