// The HDF5 file of one forward run: resolved configuration, summary, load curve, break record,
// particle radii and snapshots, plus an XDMF index beside it when there are snapshots.
//
// Layout (SI units; the unit is the dataset name's suffix):
//   /config_toml                       string, the resolved configuration
//   /summary                           group; attributes only (see ResultFileSummary)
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

// The /summary attributes, read back.
struct ResultFileSummary {
  std::string scene, status, message;
  double peak_stress_Pa = 0, peak_force_N = 0, strain_at_peak = 0, deflection_at_peak_m = 0;
  double modulus = 0;  // [Pa] for compression, [N/m] for bending: see modulus_unit
  std::string modulus_unit;
  std::int64_t particles = 0, bonds = 0, broken_tension = 0, broken_shear = 0;
  std::int64_t steps = 0, failed_step = -1;
  double dt_s = 0, dt_critical_s = 0, wall_s = 0;
  double work_input_J = 0, kinetic_energy_J = 0, strain_energy_J = 0;
  std::int64_t snapshots = 0;  // number of /snapshots/<NNNNNN> groups
};

ResultFileSummary read_result_summary(const std::string& path);

// Name of snapshot i inside /snapshots ("000042").
std::string snapshot_name(std::size_t i);

}  // namespace io
