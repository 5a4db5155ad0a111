#pragma once
// The Lagrangian mode of `grainflow correlate` (analysis.mode = "lagrangian"): its
// configuration keys (tracking.*) and its run loop. cmd_correlate.cpp reads the keys the
// two modes share and hands over here.

#include <string>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/dic/correlator.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/image_series.h"
#include "grainflow/dic/strain.h"

namespace grainflow::tools {

// Adds analysis.mode and the tracking.* keys to the correlate schema.
void add_tracking_keys(config::Schema& schema);

bool lagrangian_mode(const config::Config& c);

// Tracks the facets through every frame of `series` (frame 0 the reference stage) and
// writes output.file; the same progress, interruption, output and resume rules as the
// Eulerian mode (a resumed run goes on from the last saved tracking state; a resumed
// file may differ from the stored configuration in `run_only_keys` only).
void run_tracking(const config::Config& c, dic::ImageSeries& series, const dic::FacetGrid& grid,
                  const dic::CorrelationParams& correlation, const dic::PhysicalParams& physical,
                  const dic::StrainParams& strain, const std::vector<std::string>& run_only_keys);

}  // namespace grainflow::tools
