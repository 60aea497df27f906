// The confined compression tests of sea ice (and the saline and freshwater ice they are compared
// with) in datasets/confined/confined.toml: what each study tested, what was read of it, and the
// confined strengths where a source gave them. Strict like datasets/bohai.h: a missing or
// mistyped key, an unknown key or a value out of range is a DatasetError naming the file, the key
// and what was expected.
#pragma once

#include <string>
#include <vector>

namespace datasets {

// How a study set the side stress: a constant ratio to the axial stress, a constant pressure,
// measured (not controlled) side loads, or plane strain (side plates that do not move).
enum class ConfinementKind { Ratio, Pressure, Measured, PlaneStrain };

// One published confined strength: the ratio (or pressure) it was tested at and the confined
// strength over the unconfined one of the same ice, with its spread.
struct ConfinedStrength {
  double confinement = 0;  // sigma_2 / sigma_1 [-] (Ratio) or the pressure [MPa] (Pressure)
  double strain_rate_1_s = 0;
  double temperature_C = 0;
  double strength_ratio = 0;  // sigma_1 at failure over the unconfined sigma_c [-]
  double spread = 0;          // one standard deviation of strength_ratio [-]
  int samples = 0;
  std::string source;  // the table or figure it was read from
};

// The end of the rising branch of a biaxial failure envelope: the ratio R_t up to which the
// strength rises with confinement, at a temperature.
struct TransitionRatio {
  double temperature_C = 0;
  double ratio = 0;
};

struct ConfinedStudy {
  std::string id, reference, read, ice, loading, test;
  ConfinementKind confinement = ConfinementKind::Ratio;
  std::vector<double> confinement_values;  // the ratios [-] or pressures [MPa] tested
  std::vector<double> temperatures_C, strain_rates_1_s;
  int samples = 0;  // 0: not read
  std::vector<std::string> findings, not_known;
  std::vector<ConfinedStrength> strengths;  // empty unless a source gave them
  std::vector<TransitionRatio> transitions;
};

struct ConfinedDataset {
  std::string path, read_from, licence;
  std::vector<ConfinedStudy> studies;  // in the file's order; ids unique
};

// The file shipped in the source tree: ICEDEM_DATASETS_DIR/confined/confined.toml.
std::string default_confined_path();

ConfinedDataset load_confined(const std::string& path = default_confined_path());

// The study with this id (a reference into d); an unknown id is a DatasetError listing the known
// ones.
const ConfinedStudy& find_study(const ConfinedDataset& d, const std::string& id);

// The published strength ratio of a study at a confinement value (exact match): the target a
// confined calibration fits. A study without one there is a DatasetError saying so, and that
// the confined strength must then be given explicitly.
const ConfinedStrength& strength_at(const ConfinedStudy& s, double confinement);

}  // namespace datasets
