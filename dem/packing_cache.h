// Random packings built once per spec and seed in a process: a calibration runs the same
// samples at every point (the bond parameters change, the geometry does not), and the packing
// (a bisection of FIRE quenches) is the costly part of a sample's setup. The cache holds
// the packings most recently asked for; concurrent requests for one spec wait for one build.
// A hit returns exactly the packing a build would (pack_random is deterministic per spec).
#pragma once

#include "dem/random_packing.h"

namespace dem {

// pack_random(spec), built at most once while it stays among the cached packings. `hook` hears
// the trials of a build made by this call (none on a hit, nor while another call builds it).
RandomPacking pack_random_cached(const RandomPackingSpec& spec, const PackingHook& hook = {});

struct PackingCacheStats {
  long long builds = 0, hits = 0;
  double build_s = 0;  // wall time spent building [s]
  double saved_s = 0;  // build time of the packings each hit reused [s]
};
PackingCacheStats packing_cache_stats();

// Drops every cached packing and zeroes the statistics (tests; memory).
void clear_packing_cache();

// Packings kept (default 64: a 3,000-sphere packing holds about 100 kB); 0 turns caching off.
void set_packing_cache_capacity(int packings);

}  // namespace dem
