// Published empirical relations for sea ice: brine volume from temperature and salinity, and the
// uniaxial compressive and flexural strengths from porosity and strain rate. They are generic
// relations from the literature (sources at each function and in datasets/README.md), fitted to
// Arctic and laboratory ice: they are NOT fits to Bohai Sea ice.
//
// Units: each relation stays in the units its authors fitted it in (degC, ppt = parts per
// thousand by volume or mass, 1/s, MPa), and every name carries its unit. Converting the
// coefficients to SI would hide them from a check against the papers; the results only reach
// the DEM as calibration targets, which are quoted in MPa at that edge too.
//
// Ranges: every relation refuses (RangeError) an input outside the range it was fitted over
// unless policy.extrapolate is set; inputs outside the physical domain (ice at or above 0 C,
// negative salinity, a porosity at which the strength would vanish) are refused always.
#pragma once

#include <string>
#include <string_view>

#include "datasets/range.h"

namespace datasets {

// ---- Brine volume ----------------------------------------------------------------------------

enum class BrineFormula {
  Auto,                // choose by temperature (brine_volume() below says which and why)
  FrankensteinGarner,  // Frankenstein & Garner (1967)
  CoxWeeks,            // Cox & Weeks (1983); Lepparanta & Manninen (1988) above -2 C
};

// Frankenstein & Garner (1967), J. Glaciol. 6(48), 943-944, doi:10.3189/S0022143000020244:
//   nu_b [ppt] = S [ppt] (49.185 / |T [C]| + 0.532),  valid -22.9 <= T <= -0.5 C.
inline constexpr Range kFrankensteinGarnerTemperature_C{-22.9, -0.5};
double brine_volume_frankenstein_garner_ppt(double temperature_C, double salinity_ppt,
                                            const RangePolicy& policy = {});

// Cox & Weeks (1983), J. Glaciol. 29(102), 306-316: nu_b / V = rho S / F1(T) and
// nu_a / V = 1 - rho / rho_i + rho S F2(T) / F1(T), with rho the bulk density [g/cm^3], S in
// ppt and F1, F2 cubic polynomials of the temperature T [C]. Eliminating rho for a given air
// volume nu_a:
//   rho_i = 0.917 - 1.403e-4 T  [g/cm^3]  (pure ice, Pounder 1965)
//   nu_b / V = (1 - nu_a / V) rho_i S / (F1(T) - rho_i S F2(T))  (a fraction; x 1000 for ppt).
// Coefficients F(T) = c0 + c1 T + c2 T^2 + c3 T^3:
//   Cox & Weeks (1983),  -22.9 <= T < -2 C:  F1 = -4.732, -22.45, -0.6397, -0.01074
//                                            F2 = 8.903e-2, -1.763e-2, -5.330e-4, -8.801e-6
//   Cox & Weeks (1983),  -30 <= T < -22.9 C: F1 = 9899, 1309, 55.27, 0.7160
//                                            F2 = 8.547, 1.089, 4.518e-2, 5.819e-4
//   Lepparanta & Manninen (1988), -2 <= T < 0 C (warm, low-salinity ice):
//                                            F1 = -4.1221e-2, -18.407, 0.58402, 0.21454
//                                            F2 = 9.0312e-2, -1.6111e-2, 1.2291e-4, 1.3603e-4
// (Coefficients as transcribed in the SMRT model, smrt/permittivity/brine.py, and agreeing
// with independent public MATLAB scripts; see datasets/README.md for what was verified.)
inline constexpr Range kCoxWeeksTemperature_C{-30.0, -2.0, false, true};
inline constexpr Range kLepparantaManninenTemperature_C{-2.0, 0.0, false, true};
double brine_volume_cox_weeks_ppt(double temperature_C, double salinity_ppt,
                                  double air_volume_ppt = 0.0, const RangePolicy& policy = {});

struct BrineVolume {
  double ppt = 0.0;                           // brine volume nu_b [ppt]
  BrineFormula formula = BrineFormula::Auto;  // the one used (never Auto)
  std::string id;      // "frankenstein-garner-1967", "cox-weeks-1983", "lepparanta-manninen-1988"
  std::string source;  // for example "Frankenstein & Garner (1967)"
  std::string reason;  // why this formula, in one sentence
};

// Brine volume by the requested formula; Auto takes Frankenstein & Garner (1967) from -22.9 to
// -2 C (the simple relation of the ice-engineering literature, inside its fitted range),
// Lepparanta & Manninen (1988) above -2 C (Frankenstein & Garner stops at -0.5 C and overstates
// warm, low-salinity ice) and Cox & Weeks (1983) below -22.9 C. The air volume only enters the
// Cox & Weeks relation.
BrineVolume brine_volume(double temperature_C, double salinity_ppt,
                         BrineFormula formula = BrineFormula::Auto, double air_volume_ppt = 0.0,
                         const RangePolicy& policy = {});

std::string to_string(BrineFormula formula);  // "auto", "frankenstein-garner", "cox-weeks"
BrineFormula parse_brine_formula(std::string_view name);  // throws std::invalid_argument

// ---- Flexural strength -----------------------------------------------------------------------

// Timco & O'Brien (1994), "Flexural strength equation for sea ice", Cold Reg. Sci. Technol.
// 22(3), 285-298:
//   sigma_f [MPa] = 1.76 exp(-5.88 sqrt(nu_b)),  nu_b the brine volume as a fraction (ppt/1000).
// No strain-rate dependence. The fitted brine-volume range could not be checked against the
// paper here: 0 to 300 ppt is a provisional guard of this project (see datasets/README.md).
inline constexpr Range kTimcoOBrienBrineVolume_ppt{0.0, 300.0};
double flexural_strength_timco_obrien_MPa(double brine_volume_ppt, const RangePolicy& policy = {});

// ---- Uniaxial compressive strength -----------------------------------------------------------

enum class IceType {
  Granular,            // granular (frazil, snow) ice
  HorizontalColumnar,  // columnar ice loaded horizontally, across the columns
  VerticalColumnar,    // columnar ice loaded vertically, along the columns
};

std::string to_string(IceType type);  // "granular", "horizontal-columnar", "vertical-columnar"
IceType parse_ice_type(std::string_view name);  // throws std::invalid_argument

struct TimcoFrederkingCoefficients {
  double A = 0.0;      // strength scale [MPa s^0.22]
  double B_ppt = 0.0;  // porosity at which the strength vanishes [ppt]
};

// Timco & Frederking (1990), Cold Reg. Sci. Technol. 17(3), 227-240,
// doi:10.1016/S0165-232X(05)80003-5:
//   sigma_c [MPa] = A eps_rate^0.22 (1 - sqrt(nu_T / B)),  eps_rate in 1/s, nu_T the total
//   porosity (brine + air) in ppt; (A, B) = (37, 270) horizontal columnar, (160, 200) vertical
//   columnar, (49, 280) granular. Valid 1e-7 <= eps_rate <= 1e-3 1/s.
inline constexpr Range kTimcoFrederkingStrainRate_1_s{1e-7, 1e-3};
TimcoFrederkingCoefficients timco_frederking_coefficients(IceType type);
double compressive_strength_timco_frederking_MPa(double strain_rate_1_s, double total_porosity_ppt,
                                                 IceType type, const RangePolicy& policy = {});

}  // namespace datasets
