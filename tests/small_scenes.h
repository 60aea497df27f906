// The small scenes the calibration tests share, as --set overrides of the example files
// (compression.* reaches the confined prism too: it is a compression scene).
#pragma once

#include <string>
#include <vector>

namespace small_scenes {

// Compression (and confined) prism at D = 40 mm, 32 particles; a 300 mm lattice beam at
// D = 24 mm: about 0.1 s a forward point.
inline const std::vector<std::string> kLattice = {
    "compression.diameter_mm=40", "bending.diameter_mm=24", "bending.length_mm=300",
    "bending.span_mm=240", "bending.loading_speed_m_s=0.0125"};

// A tiny random compression sample (48 x 48 x 72 mm at D = 12 mm) and the small lattice beam with
// a position jitter, so that every scene draws its sample by seed.
inline const std::vector<std::string> kTinyRandom = {"compression.lattice=\"random\"",
                                                     "compression.diameter_mm=12",
                                                     "compression.a1_mm=48",
                                                     "compression.a2_mm=48",
                                                     "compression.height_mm=72",
                                                     "bending.diameter_mm=24",
                                                     "bending.length_mm=300",
                                                     "bending.span_mm=240",
                                                     "bending.loading_speed_m_s=0.0125",
                                                     "imperfections.position_jitter=0.0005"};

}  // namespace small_scenes
