#pragma once
// Upkeep of the local map after each tracked frame: depth filter updates from the tracked
// features, and removal of landmarks that keep failing.

#include "frontend/visual/frame.h"
#include "frontend/visual/local_map.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

// Triangulates each tracked corner against its anchor keyframe and fuses the inverse
// distance into the landmark's seed (frontend/visual/depth_filter.h), then moves the
// landmark to the seed's mean. Skipped below min_parallax_deg, where a triangulation carries
// no depth, and for edgelets, whose position along the edge is not measured. Returns the
// number of seeds updated.
int UpdateDepthFilters(const StereoCamera& camera, const DepthFilterConfig& config,
                       const Frame& frame, LocalMap* map);

// Removes landmarks with max_failed_alignments consecutive failed alignments, and those
// whose depth filter, after min_updates_to_cull updates, holds them an outlier more likely
// than min_inlier_ratio allows. Returns the number removed.
int CullLandmarks(const TrackingConfig& tracking, const DepthFilterConfig& depth_filter,
                  LocalMap* map);

}  // namespace perch::frontend
