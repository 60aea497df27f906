// A response table (calibrate/workflow/response_table.h) in HDF5, as `icedem table` writes it and
// `invert --table` and `calibrate --table` read it back, checked as strictly as a user's input.
//
// File layout (sealed: io/file_seal.h, written atomically):
//   root attributes  kind = "response table", format = 1, fingerprint (of the scenes' resolved run
//                    configurations, cal::scenes_fingerprint), parameter ("mu_b" | "alpha"),
//                    fixed ("alpha" | "mu_b"), fixed_value, range_lower, range_upper, points,
//                    sigma_n_ref_MPa, realizations, seed_compression, seed_bending
//   /t, /sigma_c_over_sigma_n, /sigma_c_over_sigma_n_sem, /sigma_f_over_sigma_n,
//   /sigma_f_over_sigma_n_sem, /ratio   float64, one value per successful grid point
//   /scenes          text: the resolved run configurations the fingerprint is taken of
//   /options         group: the command's options, one string attribute each
#pragma once

#include <map>
#include <string>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/workflow/response_table.h"

namespace cal {

// The fingerprint a table carries: fingerprint_of the forward's resolved scenes.
std::string scenes_fingerprint(const DemForward& forward);

// Writes the table (replacing path atomically); options are stored as attributes of /options,
// scenes as /scenes. Throws std::runtime_error naming path.
void write_response_table(const std::string& path, const ResponseTable& table,
                          const std::string& scenes,
                          const std::map<std::string, std::string>& options);

// Reads a table back. Throws io::ConfigError naming the file and what is wrong: not a file, a
// broken seal, another kind, a missing attribute or dataset, lengths that differ, a NaN or
// non-positive value where a strength belongs, t not ascending or outside the range, a ratio that
// is not the two strengths' quotient, an options group that is missing.
ResponseTable read_response_table(const std::string& path);

// Throws io::ConfigError naming path when the table was built on other scenes than forward's.
void check_table_scenes(const ResponseTable& table, const std::string& path,
                        const DemForward& forward);

}  // namespace cal
