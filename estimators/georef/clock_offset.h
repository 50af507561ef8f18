// The camera clock's offset from UTC, found from the photos themselves: each photo's own
// position (EXIF GPS) against a GNSS track.
//
//   ClockOffset c = estimate_clock_offset(camera_times, photo_positions, track);
//   Timestamp utc = camera_time + seconds_to_ns(c.offset_s);
#pragma once

#include <Eigen/Core>

#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/sensors/gnss/gnss_track.h"

namespace skyfix {

// The camera clock's offset: UTC = camera time + offset. Found by matching each photo's own
// position (EXIF GPS, in the track's frame) with the track at camera time + offset: the
// offset that minimises the median horizontal distance, searched in 1 s steps over
// [-search_s, search_s] wherever at least half the photos fall inside the track, then refined
// to 1 ms by golden-section search.
struct ClockOffset {
  double offset_s = 0;
  double median_distance_m = 0;  // at the offset
  int photos = 0;                // with a time and a position
  int covered = 0;               // of those, inside the track at the offset
};
// Throws Error when fewer than 2 photos have a time and a position, or no offset puts half of
// them inside the track.
ClockOffset estimate_clock_offset(const std::vector<Timestamp>& camera_times,
                                  const std::vector<Eigen::Vector3d>& photo_positions, const TrackInterpolator& track,
                                  double search_s = 86400);

}  // namespace skyfix
