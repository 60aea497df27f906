// `icedem ice`: brine volume, sigma_c, sigma_f and their ratio from the generic published
// relations of datasets/ice_targets.h (no physics here). The hidden --pairs-csv PATH writes
// datasets/examples/pairs_synthetic.csv from the same relations.
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "apps/commands.h"
#include "datasets/errors.h"
#include "datasets/ice_targets.h"
#include "datasets/synthetic_pairs.h"
#include "io/json.h"

namespace app {

namespace {

struct IceOptions {
  double temperature_C = 0.0;
  double salinity_ppt = 0.0;
  double strain_rate_1_s = 0.0;
  double air_volume_ppt = 0.0;
  std::string ice_type = "granular";
  std::string brine_formula = "auto";
  bool extrapolate = false;
  bool json = false;
  std::string pairs_csv;
  CLI::Option* temperature = nullptr;
  CLI::Option* salinity = nullptr;
  CLI::Option* strain_rate = nullptr;
  CLI::Option* air_volume = nullptr;
};

constexpr const char* kDisclaimer = datasets::kGenericRelationsNote;

void write_pairs_csv(const std::string& path) {
  const std::string csv = datasets::synthetic_pairs_csv();
  if (path == "-") {
    std::fputs(csv.c_str(), stdout);
    return;
  }
  std::ofstream out(path, std::ios::binary);
  out << csv;
  if (!out) throw Exit(kExitBadInput, "ice: --pairs-csv " + path + ": cannot write the file");
}

void print_text(const datasets::IceDescription& d, const datasets::IceTargets& t) {
  std::printf("Sea-ice strengths from %s.\n", kDisclaimer);
  std::printf("  temperature        %g C\n", d.temperature_C);
  std::printf("  salinity           %g ppt\n", d.salinity_ppt);
  std::printf("  strain rate        %g 1/s\n", d.strain_rate_1_s);
  std::printf("  ice type           %s\n", datasets::to_string(d.ice_type).c_str());
  std::printf("  brine volume       %.2f ppt   from %s\n", t.brine_volume_ppt,
              t.brine_source.c_str());
  std::printf("  total porosity     %.2f ppt\n", t.total_porosity_ppt);
  std::printf("  sigma_c            %.3f MPa   from %s\n", t.sigma_c_MPa,
              t.compressive_source.c_str());
  std::printf("  sigma_f            %.3f MPa   from %s\n", t.sigma_f_MPa,
              t.flexural_source.c_str());
  std::printf("  sigma_c / sigma_f  %.3f\n", t.ratio);
  for (const std::string& note : t.notes) {
    if (note != std::string(kDisclaimer)) std::printf("note: %s\n", note.c_str());
  }
}

void print_json(const datasets::IceDescription& d, const datasets::IceTargets& t) {
  io::Json j;
  j.add("temperature_C", d.temperature_C)
      .add("salinity_ppt", d.salinity_ppt)
      .add("strain_rate_1_s", d.strain_rate_1_s)
      .add("ice_type", datasets::to_string(d.ice_type))
      .add("brine_volume_ppt", t.brine_volume_ppt)
      .add("brine_formula", t.brine_formula)
      .add("brine_source", t.brine_source)
      .add("total_porosity_ppt", t.total_porosity_ppt)
      .add("sigma_c_MPa", t.sigma_c_MPa)
      .add("sigma_f_MPa", t.sigma_f_MPa)
      .add("ratio", t.ratio)
      .add("compressive_source", t.compressive_source)
      .add("flexural_source", t.flexural_source)
      .add("extrapolated", t.extrapolated)
      .add("note", kDisclaimer)
      .add("notes", t.notes);
  std::printf("%s\n", j.str().c_str());
}

void run(const IceOptions& o) {
  if (!o.pairs_csv.empty()) {
    write_pairs_csv(o.pairs_csv);
    return;
  }
  for (const CLI::Option* opt : {o.temperature, o.salinity, o.strain_rate}) {
    if (opt->count() == 0) throw Exit(kExitBadInput, "ice: " + opt->get_name() + " is required");
  }
  datasets::IceDescription d;
  d.temperature_C = o.temperature_C;
  d.salinity_ppt = o.salinity_ppt;
  d.strain_rate_1_s = o.strain_rate_1_s;
  d.ice_type = datasets::parse_ice_type(o.ice_type);
  d.brine_formula = datasets::parse_brine_formula(o.brine_formula);
  if (o.air_volume->count() > 0) d.air_volume_ppt = o.air_volume_ppt;
  d.extrapolate = o.extrapolate;
  try {
    const datasets::IceTargets t = datasets::ice_targets(d);
    if (o.json) {
      print_json(d, t);
    } else {
      print_text(d, t);
    }
  } catch (const datasets::RangeError& e) {
    const std::string hint = e.overridable ? " (--extrapolate)" : "";
    throw Exit(kExitBadInput, std::string("ice: ") + e.what() + hint);
  }
}

}  // namespace

void add_ice_command(CLI::App& app) {
  auto o = std::make_shared<IceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ice",
      "Brine volume, sigma_c, sigma_f and sigma_c / sigma_f of sea ice from generic published "
      "relations (Frankenstein & Garner 1967, Cox & Weeks 1983, Timco & Frederking 1990, "
      "Timco & O'Brien 1994); not fits to Bohai Sea ice");
  o->temperature = cmd->add_option("--temperature", o->temperature_C, "ice temperature [C]");
  o->salinity = cmd->add_option("--salinity", o->salinity_ppt, "bulk ice salinity [ppt]");
  o->strain_rate = cmd->add_option("--strain-rate", o->strain_rate_1_s,
                                   "strain rate of the compression test [1/s], 1e-7 to 1e-3");
  cmd->add_option("--ice-type", o->ice_type, "crystal type and loading direction")
      ->check(CLI::IsMember({"granular", "horizontal-columnar", "vertical-columnar"}))
      ->capture_default_str();
  o->air_volume = cmd->add_option(
      "--air-volume", o->air_volume_ppt,
      "air volume [ppt]; without it the total porosity is taken equal to the brine volume");
  cmd->add_option("--brine-formula", o->brine_formula, "brine volume relation")
      ->check(CLI::IsMember({"auto", "frankenstein-garner", "cox-weeks"}))
      ->capture_default_str();
  cmd->add_flag("--extrapolate", o->extrapolate,
                "compute outside the ranges the relations were fitted over (noted in the output)");
  cmd->add_flag("--json", o->json, "print exactly one JSON object on stdout");
  // Hidden: regenerates datasets/examples/pairs_synthetic.csv ("-" for stdout).
  cmd->add_option("--pairs-csv", o->pairs_csv, "write the synthetic pairs CSV")->group("");
  cmd->callback([o] {
    try {
      run(*o);
    } catch (const std::invalid_argument& e) {
      throw Exit(kExitBadInput, std::string("ice: ") + e.what());
    }
  });
}

}  // namespace app
