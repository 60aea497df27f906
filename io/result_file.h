// The HDF5 file of one forward run: resolved configuration, summary, load curve, break record,
// particle radii and snapshots, plus an XDMF index beside it when there are snapshots.
//
// Layout (SI units; the unit is the dataset name's suffix):
//   /config_toml                       string, the resolved configuration
//   /summary, /packing                 groups of attributes: io/result_fields.h, in SI
//   /curve/{time_s, displacement_m, force_N, stress_Pa, strain}        1-D, same length
//   /breaks/{step int64, time_s, mode int8, bond int32, position_m n x 3}
//   /particles/radius_m                1-D
//   /snapshots/<NNNNNN>/{position_m N x 3, velocity_m_s N x 3, damage N}, attributes step, time_s
// Empty vectors give zero-length datasets, so every path above always exists.
#pragma once

#include <cstdint>
#include <string>

#include "dem/result.h"

namespace io {

// Writes `r` to `path` atomically (see write_atomically), and `<stem>.xmf` beside it when
// there are snapshots. Throws std::runtime_error naming the path on any failure, including a
// result whose arrays disagree in length; no partial file is left behind.
void write_result_file(const std::string& path, const dem::Result& r,
                       const std::string& resolved_config_toml);

// The /summary and /packing attributes, read back.
struct ResultFileSummary {
  // Every field of io/result_fields.h the file keeps; no curve, breaks, radii or snapshots.
  dem::Result result;
  std::string modulus_unit;    // of result.modulus: "Pa" (compression) or "N/m" (bending)
  std::int64_t snapshots = 0;  // number of /snapshots/<NNNNNN> groups
};

// Throws std::runtime_error naming the path when the file lacks a field or is not a result.
ResultFileSummary read_result_summary(const std::string& path);

// Name of snapshot i inside /snapshots ("000042").
std::string snapshot_name(std::size_t i);

}  // namespace io
