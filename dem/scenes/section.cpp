// The section rules shared by both scenes (docs/model.md 5.6).
#include "dem/scenes/scene.h"

namespace dem {

const char* to_string(SectionRule rule) {
  switch (rule) {
    case SectionRule::Nominal:
      return "nominal";
    case SectionRule::Envelope:
      return "envelope";
    case SectionRule::Tributary:
      return "tributary";
  }
  return "unknown";
}

SectionSides SectionChoices::pick(SectionRule rule) const {
  switch (rule) {
    case SectionRule::Nominal:
      return nominal;
    case SectionRule::Envelope:
      return envelope;
    case SectionRule::Tributary:
      return tributary;
  }
  return nominal;
}

}  // namespace dem
