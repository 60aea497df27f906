// The reader a resumed calibration trusts (cal::JournalFile on an existing file, through
// io::TableFile::open: the file's seal, its row checksums, then calibrate/workflow/journal_check).
// The problem is the one the file names (its calibration_toml and fingerprint), so the fuzzer
// reaches the row checks rather than stopping at "another problem". Refusals must be
// io::TableMismatch (its TableDamaged included) or, for a file HDF5 cannot read or a
// calibration_toml that is not one, std::runtime_error / io::ConfigError. Accepted rows must hold
// what journal_check promises: finite positive strengths, a point inside the bounds, at least one
// realization. Half of the mutations of a readable journal edit one cell behind the seal and the
// row checksums (fuzz/table_mutator.h), so that the row checks are reached.
#include <cmath>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "fuzz/fuzz_common.h"
#include "fuzz/table_mutator.h"
#include "io/table_file.h"
#include "io/toml_text.h"

namespace {

void check_accepted(const cal::JournalFile& j, const cal::ParameterSpace& space) {
  for (const cal::Evaluation& e : j.evaluations()) {
    const cal::Point& p = e.point;
    if (!(std::isfinite(p.sigma_n_MPa) && p.sigma_n_MPa > 0 && std::isfinite(p.sigma_s_MPa) &&
          p.sigma_s_MPa > 0 && std::isfinite(p.mu_b) && p.mu_b >= 0))
      fuzz::violated("an accepted journal row holds a non-finite or non-positive parameter",
                     std::to_string(e.index));
    if (e.strengths.realizations < 1)
      fuzz::violated("an accepted journal row has no realization", std::to_string(e.index));
    if (std::isinf(e.strengths.sigma_c_MPa) || std::isinf(e.strengths.sigma_f_MPa))
      fuzz::violated("an accepted journal row holds an infinite strength", std::to_string(e.index));
    for (const cal::ParamSpec& s : space.specs())
      if (!s.fixed) {
        const double v = cal::value_of(p, s.param);
        if (v < s.lower * (1 - 1e-6) || v > s.upper * (1 + 1e-6))
          fuzz::violated("an accepted journal row lies outside the bounds",
                         cal::to_string(s.param));
      }
  }
}

}  // namespace

ICEDEM_FUZZ_TABLE_MUTATOR("journal")

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "journal.h5");
  try {
    const io::TableFile raw = io::TableFile::open(path, "journal");
    const auto toml = raw.spec().texts.find("calibration_toml");
    if (toml == raw.spec().texts.end() || io::non_ascii_outside_strings(toml->second)) return 0;
    const cal::CalibrationConfig c = cal::parse_calibration(
        toml::parse(toml->second, std::string_view("calibration_toml")), path);
    const cal::ParameterSpace space = cal::make_space(c);
    const cal::JournalFile j(path, space, cal::make_targets(c), raw.fingerprint(), raw.spec().texts,
                             /*restart=*/false);
    check_accepted(j, space);
  } catch (const io::TableMismatch&) {
  } catch (const io::ConfigError&) {
  } catch (const toml::parse_error&) {
  } catch (const std::invalid_argument&) {  // make_space / make_targets of a bad problem
  } catch (const std::runtime_error&) {
  }
  return 0;
}
