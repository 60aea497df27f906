// `icedem analyze FILE.h5 [--json]`: the paper's relations (Eqs. 12-14), the strength-ratio
// ranges and the docs/model.md 9 scaling law, fitted from a sweep table (study/analysis.h),
// beside the paper's values. --json prints exactly one object on stdout.
#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "calibrate/problem/report_text.h"
#include "io/json.h"
#include "io/table_file.h"
#include "study/analysis.h"

namespace app {

namespace {

namespace paper = study::paper;

struct AnalyzeArgs {
  std::string file;
  bool json = false;
};

std::string ratio_array(const std::vector<study::RatioStats>& v) {
  std::vector<io::Json> out;
  for (const study::RatioStats& r : v) {
    io::Json j;
    j.add("mu_b", r.mu_b).add("n", static_cast<long long>(r.n)).add("min", r.min);
    j.add("max", r.max).add("mean", r.mean);
    out.push_back(j);
  }
  return io::Json::array(out);
}

std::string per_mu_array(const std::vector<study::MuFit>& v) {
  std::vector<io::Json> out;
  for (const study::MuFit& m : v) {
    io::Json j;
    j.add("mu_b", m.mu_b).add("slope", m.fit.slope).add("r2", m.fit.r2);
    j.add("n", static_cast<long long>(m.fit.n));
    out.push_back(j);
  }
  return io::Json::array(out);
}

std::string num(double v, const char* fmt = "%.3g") {
  return cal::shown(v, fmt, "n/a");
}

std::string percent(double v) {
  return std::isfinite(v) ? num(100 * v, "%.2g") + " %" : "n/a";
}

std::string join_values(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s;
}

double mean_of(const study::RatioStats* r) {
  return r ? r->mean : study::kUnset;
}

void print_json(const study::Analysis& a, const std::string& file, long long expected) {
  io::Json j, e12, e13, e14;
  e12.add("slope", a.eq12.slope).add("intercept", a.eq12.intercept).add("r2", a.eq12.r2);
  e13.add("slope", a.eq13.slope).add("intercept", a.eq13.intercept).add("r2", a.eq13.r2);
  e14.add("slope", a.eq14.slope).add("r2", a.eq14.r2);
  j.add("eq12", e12).add("eq13", e13).add("eq14", e14);
  j.add("runs", static_cast<long long>(a.runs)).add("failed", static_cast<long long>(a.failed));
  j.add("contact_lost", static_cast<long long>(a.contact_lost));

  j.add("file", file).add("expected_runs", expected);
  j.add("complete", expected >= 0 && static_cast<long long>(a.runs) >= expected);
  j.add("pairs", static_cast<long long>(a.pairs));
  io::Json n;
  n.add("eq12", static_cast<long long>(a.eq12.n)).add("eq13", static_cast<long long>(a.eq13.n));
  n.add("eq14", static_cast<long long>(a.eq14.n));
  j.add("fit_points", n);
  j.raw("eq13_per_mu", per_mu_array(a.eq13_per_mu));
  j.raw("eq14_per_mu", per_mu_array(a.eq14_per_mu));
  j.raw("ratio_grid", ratio_array(a.ratio_grid));
  j.raw("ratio_diagonal", ratio_array(a.ratio_diagonal));
  const study::RatioStats* mu0 = study::at_mu(a.ratio_grid, 0.0);
  io::Json r0;
  r0.add("min", mu0 ? mu0->min : study::kUnset).add("max", mu0 ? mu0->max : study::kUnset);
  r0.add("paper_min", paper::kRatioMinMu0).add("paper_max", paper::kRatioMaxMu0);
  j.add("ratio_mu0", r0);
  io::Json d2, d3;
  d2.add("mean", mean_of(study::at_mu(a.ratio_diagonal, 0.2)))
      .add("paper", paper::kDiagonalRatioMu02);
  d3.add("mean", mean_of(study::at_mu(a.ratio_diagonal, 0.3)))
      .add("paper", paper::kDiagonalRatioMu03);
  j.add("diagonal_mu0.2", d2).add("diagonal_mu0.3", d3);
  std::vector<io::Json> sc;
  for (const study::ScalingCheck& c : a.scaling) {
    io::Json s, w;
    w.add("alpha", c.worst.alpha).add("mu_b", c.worst.mu_b).add("others", c.worst.others);
    w.add("sigma_n_MPa", c.worst.sigma_n).add("sigma_over_sigma_n", c.worst.normalised);
    s.add("scene", c.scene).add("groups", static_cast<long long>(c.groups));
    s.add("median_spread", c.median_spread).add("max_spread", c.max_spread).add("worst", w);
    sc.push_back(s);
  }
  j.raw("scaling", io::Json::array(sc));
  io::Json p;
  p.add("eq12_slope", paper::kEq12Slope).add("eq12_intercept", paper::kEq12Intercept);
  p.add("eq13_slope", paper::kEq13Slope).add("eq13_intercept", paper::kEq13Intercept);
  p.add("eq14_slope", paper::kEq14Slope);
  j.add("paper", p);
  std::printf("%s\n", j.str().c_str());
}

void print_text(const study::Analysis& a, const std::string& file, const std::string& name,
                long long expected) {
  std::printf("analysis of %s (sweep %s): %zu runs", file.c_str(), name.c_str(), a.runs);
  if (expected >= 0 && static_cast<long long>(a.runs) < expected)
    std::printf(" of %lld (incomplete)", expected);
  std::printf(", %zu failed, %zu points with both tests\n", a.failed, a.pairs);
  if (a.contact_lost > 0)
    std::printf(
        "%zu ok runs left out: their loading tool lost contact with the sample before any bond\n"
        "broke (the sample slid on the other tools), so their peak is not a strength\n",
        a.contact_lost);
  std::printf("\n");

  std::printf("%-44s %-34s %s\n", "relation", "this study", "paper");
  std::printf("%-44s a %-6s b %-6s r2 %-6s n %-4zu %s\n",
              "Eq. 12  sigma_c/sigma_f = a mu_b + b (diag.)", num(a.eq12.slope).c_str(),
              num(a.eq12.intercept).c_str(), num(a.eq12.r2).c_str(), a.eq12.n, "a 6.59 b 1.57");
  std::printf("%-44s c %-6s d %-6s r2 %-6s n %-4zu %s\n", "Eq. 13  sigma_c/sigma_b = c mu_b + d",
              num(a.eq13.slope).c_str(), num(a.eq13.intercept).c_str(), num(a.eq13.r2).c_str(),
              a.eq13.n, "c 13.27 d 3.19");
  std::printf("%-44s e %-6s %8s r2 %-6s n %-4zu %s\n", "Eq. 14  sigma_f = e sigma_b",
              num(a.eq14.slope).c_str(), "", num(a.eq14.r2).c_str(), a.eq14.n, "e 2.03");
  const auto per_mu = [](const char* label, const std::vector<study::MuFit>& fits) {
    if (fits.empty()) return;
    std::printf("%s", label);
    for (const study::MuFit& m : fits)
      std::printf("  %s: %s (r2 %s)", num(m.mu_b).c_str(), num(m.fit.slope).c_str(),
                  num(m.fit.r2).c_str());
    std::printf("\n");
  };
  per_mu("  sigma_c / sigma_b per mu_b (Fig. 15b):", a.eq13_per_mu);
  per_mu("  sigma_f / sigma_b per mu_b (Fig. 16): ", a.eq14_per_mu);

  std::printf("\nsigma_c / sigma_f by mu_b        grid min   grid max   diagonal mean   paper\n");
  for (const study::RatioStats& g : a.ratio_grid) {
    const study::RatioStats* d = study::at_mu(a.ratio_diagonal, g.mu_b);
    std::string ref = "";
    if (std::fabs(g.mu_b) < 1e-9) ref = "grid 1.2 to 2.1 (Fig. 10c)";
    if (std::fabs(g.mu_b - 0.2) < 1e-9) ref = "diagonal about 2.6";
    if (std::fabs(g.mu_b - 0.3) < 1e-9) ref = "diagonal about 3.5";
    std::printf("  mu_b = %-6s (%3zu points)     %-10s %-10s %-15s %s\n", num(g.mu_b).c_str(), g.n,
                num(g.min).c_str(), num(g.max).c_str(), num(mean_of(d)).c_str(), ref.c_str());
  }

  std::printf("\nscaling law (docs/model.md 9): sigma / sigma_n^b at equal alpha and mu_b\n");
  if (a.scaling.empty()) std::printf("  no runs differ by a common strength factor\n");
  for (const study::ScalingCheck& c : a.scaling) {
    std::printf("  %-11s %3zu groups, spread (max - min) / mean: median %s, max %s\n",
                c.scene.c_str(), c.groups, percent(c.median_spread).c_str(),
                percent(c.max_spread).c_str());
    std::printf("              worst: alpha %s, mu_b %s%s%s: sigma_n^b [%s] MPa -> [%s]\n",
                num(c.worst.alpha).c_str(), num(c.worst.mu_b).c_str(),
                c.worst.others.empty() ? "" : ", ", c.worst.others.c_str(),
                join_values(c.worst.sigma_n).c_str(), join_values(c.worst.normalised).c_str());
  }
}

void analyze_command(const AnalyzeArgs& args) {
  std::vector<study::SweepRow> rows;
  long long expected = -1;
  std::string name;
  try {
    const io::TableFile t = io::TableFile::open(args.file);
    rows = study::sweep_rows(t);
    const auto& attrs = t.spec().attributes;
    if (const auto it = attrs.find("runs"); it != attrs.end()) expected = std::stoll(it->second);
    if (const auto it = attrs.find("name"); it != attrs.end()) name = it->second;
  } catch (const std::exception& e) {
    throw Exit(kExitBadInput, std::string("analyze: ") + e.what());
  }
  const study::Analysis a = study::analyze(rows);
  if (args.json)
    print_json(a, args.file, expected);
  else
    print_text(a, args.file, name, expected);
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyze", "Fit the paper's Eqs. 12-14 and check the scaling law on a sweep table");
  cmd->add_option("file", a->file, "Sweep table (HDF5) written by icedem sweep")->required();
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->callback([a] { analyze_command(*a); });
}

}  // namespace app
