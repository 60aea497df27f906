// XDMF (version 3) index of the particle snapshots in a result file, for ParaView / VisIt:
// a temporal collection of Polyvertex grids whose heavy data stay in the .h5 file.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace io {

// One snapshot group: <group>/position_m (points x 3), <group>/velocity_m_s (points x 3),
// <group>/damage (points).
struct XdmfFrame {
  std::string group;  // absolute HDF5 path, e.g. "/snapshots/000003"
  double time = 0;    // [s]
  std::size_t points = 0;
};

// The XML text. `h5_name` is how the .xmf refers to the .h5 (a bare file name keeps the pair
// movable); `radius_dataset` (points values, shared by all frames) becomes the radius scalar.
std::string xdmf_text(const std::string& h5_name, const std::vector<XdmfFrame>& frames,
                      const std::string& radius_dataset);

// Writes xdmf_text atomically to `xmf_path`; throws std::runtime_error naming it.
void write_xdmf(const std::string& xmf_path, const std::string& h5_name,
                const std::vector<XdmfFrame>& frames, const std::string& radius_dataset);

// "run/result.h5" -> "run/result.xmf".
std::string xdmf_path_for(const std::string& h5_path);

}  // namespace io
