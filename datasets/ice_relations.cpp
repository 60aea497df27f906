#include "datasets/ice_relations.h"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "datasets/errors.h"

namespace datasets {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Physical domains: refused whatever the extrapolate flag says.
constexpr Range kIceTemperature_C{-kInf, 0.0, true, true};  // ice is below 0 C
constexpr Range kNonNegative{0.0, kInf, false, true};
constexpr Range kPositive{0.0, kInf, true, true};
constexpr Range kVolumeFraction_ppt{0.0, 1000.0};
constexpr Range kAirVolume_ppt{0.0, 1000.0, false, true};

constexpr const char* kFrankensteinGarner = "Frankenstein & Garner (1967)";
constexpr const char* kCoxWeeks = "Cox & Weeks (1983)";
constexpr const char* kCoxWeeksLepparanta =
    "Cox & Weeks (1983) with the coefficients of Lepparanta & Manninen (1988)";
constexpr const char* kTimcoOBrien = "Timco & O'Brien (1994)";
constexpr const char* kTimcoFrederking = "Timco & Frederking (1990)";

// F(T) = c0 + c1 T + c2 T^2 + c3 T^3 (Cox & Weeks 1983, Table 1 layout).
struct Cubic {
  std::array<double, 4> c;
  double operator()(double t) const { return c[0] + t * (c[1] + t * (c[2] + t * c[3])); }
};

// Cox & Weeks (1983), -22.9 <= T < -2 C.
constexpr Cubic kF1Cw{{-4.732, -22.45, -0.6397, -0.01074}};
constexpr Cubic kF2Cw{{8.903e-2, -1.763e-2, -5.330e-4, -8.801e-6}};
// Cox & Weeks (1983), -30 <= T < -22.9 C.
constexpr Cubic kF1CwCold{{9899.0, 1309.0, 55.27, 0.7160}};
constexpr Cubic kF2CwCold{{8.547, 1.089, 4.518e-2, 5.819e-4}};
// Lepparanta & Manninen (1988), -2 <= T < 0 C.
constexpr Cubic kF1Lm{{-4.1221e-2, -18.407, 0.58402, 0.21454}};
constexpr Cubic kF2Lm{{9.0312e-2, -1.6111e-2, 1.2291e-4, 1.3603e-4}};

// A brine volume outside 0..1000 ppt means the inputs describe melted ice (or a polynomial
// beyond its zero): no flag makes that a number worth using.
double checked_brine_volume(double nu_ppt, double temperature_C, double salinity_ppt,
                            const char* relation) {
  if (kVolumeFraction_ppt.contains(nu_ppt)) return nu_ppt;
  const std::string range = kVolumeFraction_ppt.describe("brine_volume_ppt");
  throw RangeError("brine_volume_ppt", nu_ppt, range,
                   std::string(relation) + " gives brine_volume_ppt = " + format_value(nu_ppt) +
                       " at temperature_C = " + format_value(temperature_C) +
                       " and salinity_ppt = " + format_value(salinity_ppt) +
                       ", outside the physical domain " + range +
                       " (the ice would be melted); extrapolation cannot help here",
                   false);
}

}  // namespace

double brine_volume_frankenstein_garner_ppt(double temperature_C, double salinity_ppt,
                                            const RangePolicy& policy) {
  check_input("temperature_C", temperature_C, kFrankensteinGarnerTemperature_C, kIceTemperature_C,
              kFrankensteinGarner, policy);
  check_input("salinity_ppt", salinity_ppt, kNonNegative, kNonNegative, kFrankensteinGarner,
              policy);
  const double nu = salinity_ppt * (49.185 / std::abs(temperature_C) + 0.532);
  return checked_brine_volume(nu, temperature_C, salinity_ppt, kFrankensteinGarner);
}

double brine_volume_cox_weeks_ppt(double temperature_C, double salinity_ppt, double air_volume_ppt,
                                  const RangePolicy& policy) {
  const bool warm = temperature_C >= -2.0;
  const char* relation = warm ? kCoxWeeksLepparanta : kCoxWeeks;
  const Range valid{kCoxWeeksTemperature_C.min, kLepparantaManninenTemperature_C.max, false, true};
  check_input("temperature_C", temperature_C, valid, kIceTemperature_C, relation, policy);
  check_input("salinity_ppt", salinity_ppt, kNonNegative, kNonNegative, relation, policy);
  check_input("air_volume_ppt", air_volume_ppt, kAirVolume_ppt, kAirVolume_ppt, relation, policy);

  const double t = temperature_C;
  const Cubic& f1 = warm ? kF1Lm : (t >= -22.9 ? kF1Cw : kF1CwCold);
  const Cubic& f2 = warm ? kF2Lm : (t >= -22.9 ? kF2Cw : kF2CwCold);
  const double rho_i = 0.917 - 1.403e-4 * t;  // pure ice [g/cm^3], Pounder (1965)
  const double rho_s = rho_i * salinity_ppt;
  const double denominator = f1(t) - rho_s * f2(t);
  // Just below 0 C the warm F1 changes sign: the ice has melted, refused below.
  const double fraction = denominator > 0.0 ? (1.0 - air_volume_ppt / 1000.0) * rho_s / denominator
                                            : std::numeric_limits<double>::infinity();
  return checked_brine_volume(1000.0 * fraction, temperature_C, salinity_ppt, relation);
}

BrineVolume brine_volume(double temperature_C, double salinity_ppt, BrineFormula formula,
                         double air_volume_ppt, const RangePolicy& policy) {
  BrineVolume out;
  if (formula == BrineFormula::Auto) {
    if (temperature_C > -2.0) {
      formula = BrineFormula::CoxWeeks;
      out.reason =
          "above -2 C the Lepparanta & Manninen (1988) coefficients fit warm ice; "
          "Frankenstein & Garner (1967) overstates it and stops at -0.5 C";
    } else if (temperature_C >= kFrankensteinGarnerTemperature_C.min) {
      formula = BrineFormula::FrankensteinGarner;
      out.reason =
          "from -22.9 to -2 C the simple Frankenstein & Garner (1967) relation is "
          "inside its fitted range";
    } else {
      formula = BrineFormula::CoxWeeks;
      out.reason =
          "below -22.9 C, the end of Frankenstein & Garner (1967), Cox & Weeks (1983) "
          "holds to -30 C";
    }
  } else {
    out.reason = "requested explicitly";
  }
  out.formula = formula;
  if (formula == BrineFormula::FrankensteinGarner) {
    out.ppt = brine_volume_frankenstein_garner_ppt(temperature_C, salinity_ppt, policy);
    out.id = "frankenstein-garner-1967";
    out.source = kFrankensteinGarner;
  } else {
    out.ppt = brine_volume_cox_weeks_ppt(temperature_C, salinity_ppt, air_volume_ppt, policy);
    const bool warm = temperature_C >= -2.0;
    out.id = warm ? "lepparanta-manninen-1988" : "cox-weeks-1983";
    out.source = warm ? kCoxWeeksLepparanta : kCoxWeeks;
  }
  return out;
}

std::string to_string(BrineFormula formula) {
  switch (formula) {
    case BrineFormula::Auto:
      return "auto";
    case BrineFormula::FrankensteinGarner:
      return "frankenstein-garner";
    case BrineFormula::CoxWeeks:
      return "cox-weeks";
  }
  return "?";
}

BrineFormula parse_brine_formula(std::string_view name) {
  for (BrineFormula f :
       {BrineFormula::Auto, BrineFormula::FrankensteinGarner, BrineFormula::CoxWeeks}) {
    if (name == to_string(f)) return f;
  }
  throw std::invalid_argument("brine formula '" + std::string(name) +
                              "' is unknown: expected auto, frankenstein-garner or cox-weeks");
}

double flexural_strength_timco_obrien_MPa(double brine_volume_ppt, const RangePolicy& policy) {
  check_input("brine_volume_ppt", brine_volume_ppt, kTimcoOBrienBrineVolume_ppt,
              kVolumeFraction_ppt, kTimcoOBrien, policy);
  return 1.76 * std::exp(-5.88 * std::sqrt(brine_volume_ppt / 1000.0));
}

std::string to_string(IceType type) {
  switch (type) {
    case IceType::Granular:
      return "granular";
    case IceType::HorizontalColumnar:
      return "horizontal-columnar";
    case IceType::VerticalColumnar:
      return "vertical-columnar";
  }
  return "?";
}

IceType parse_ice_type(std::string_view name) {
  for (IceType t : {IceType::Granular, IceType::HorizontalColumnar, IceType::VerticalColumnar}) {
    if (name == to_string(t)) return t;
  }
  throw std::invalid_argument("ice type '" + std::string(name) +
                              "' is unknown: expected granular, horizontal-columnar or "
                              "vertical-columnar");
}

TimcoFrederkingCoefficients timco_frederking_coefficients(IceType type) {
  switch (type) {
    case IceType::Granular:
      return {49.0, 280.0};
    case IceType::HorizontalColumnar:
      return {37.0, 270.0};
    case IceType::VerticalColumnar:
      return {160.0, 200.0};
  }
  return {};
}

double compressive_strength_timco_frederking_MPa(double strain_rate_1_s, double total_porosity_ppt,
                                                 IceType type, const RangePolicy& policy) {
  const TimcoFrederkingCoefficients k = timco_frederking_coefficients(type);
  const std::string relation = std::string(kTimcoFrederking) + ", " + to_string(type) + " ice";
  check_input("strain_rate_1_s", strain_rate_1_s, kTimcoFrederkingStrainRate_1_s, kPositive,
              relation, policy);
  // At nu_T = B the strength is zero and beyond it negative: a domain, not a fitted range.
  const Range porosity{0.0, k.B_ppt, false, true};
  check_input("total_porosity_ppt", total_porosity_ppt, porosity, porosity, relation, policy);
  return k.A * std::pow(strain_rate_1_s, 0.22) * (1.0 - std::sqrt(total_porosity_ppt / k.B_ppt));
}

}  // namespace datasets
