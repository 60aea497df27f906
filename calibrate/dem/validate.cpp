#include "calibrate/dem/validate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <variant>

#include "calibrate/problem/report_text.h"
#include "parallel/thread_pool.h"

namespace cal {

namespace {

std::string pct(double v) {
  return shown(100 * v, "%+.2f");
}

// The confined columns of a table row: strength and error, or blanks.
std::string confined_cells(const std::string& strength, const std::string& err) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " %10s %8s", strength.c_str(), err.c_str());
  return buf;
}

// One error's summary line part: "err_c mean +0.12 % (sd 0.30, worst 0.51)".
std::string summary_cell(const char* name, double mean, double sd, double worst) {
  auto shown_pct = [](double v) {
    return std::isfinite(v) ? formatted(100 * v, "%.2f") : std::string("-");
  };
  return std::string(name) + " mean " + pct(mean) + " % (sd " + shown_pct(sd) + ", worst " +
         shown_pct(worst) + ")";
}

}  // namespace

std::string to_string(CaseGroup g) {
  return std::string(kCaseGroupNames.at(static_cast<std::size_t>(g)));
}

ValidationCase validation_case(std::string label, CaseGroup group, const SceneEdit& compression,
                               const SceneEdit& bending) {
  return {std::move(label), group,
          merged(set_strings(compression, SceneKind::Compression),
                 set_strings(bending, SceneKind::Bending)),
          compression, bending};
}

std::vector<ValidationCase> validation_cases(const ValidationOptions& o, const DemForward& base,
                                             const Point& p) {
  std::vector<ValidationCase> out;
  const io::RunConfig c = base.config(SceneKind::Compression, p);
  const io::RunConfig b = base.config(SceneKind::Bending, p);
  const auto& cs = std::get<dem::CompressionScene>(c.scene);
  const auto& bs = std::get<dem::BendingScene>(b.scene);
  for (double x : o.dt_fractions) {
    if (x == c.run.dt_fraction && x == b.run.dt_fraction) continue;
    SceneEdit e;
    e.dt_fraction = x;
    out.push_back(validation_case("dt_fraction " + formatted(x), CaseGroup::DtFraction, e, e));
  }
  // Speeds in m/s as in the file; the approach speed never below the loading speed.
  for (double x : o.speed_factors) {
    SceneEdit ec, eb;
    ec.loading_speed = cs.loading_speed * x;
    ec.approach_speed = std::max(*ec.loading_speed, cs.approach_speed);
    eb.loading_speed = bs.loading_speed * x;
    eb.approach_speed = std::max(*eb.loading_speed, bs.approach_speed);
    out.push_back(validation_case("speed x" + formatted(x), CaseGroup::Speed, ec, eb));
  }
  // Diameters in mm (the file's unit): 20 mm x 0.8 = 16 mm.
  for (double x : o.diameter_factors) {
    SceneEdit ec, eb;
    ec.diameter_mm = cs.diameter * 1e3 * x;
    eb.diameter_mm = bs.diameter * 1e3 * x;
    out.push_back(validation_case("diameter x" + formatted(x) + " (" + formatted(*ec.diameter_mm) +
                                      ", " + formatted(*eb.diameter_mm) + " mm)",
                                  CaseGroup::Diameter, ec, eb));
  }
  for (int s = 1; s <= o.seeds; ++s) {
    SceneEdit e;
    e.position_jitter = o.position_jitter;
    e.seed = static_cast<std::uint64_t>(s);
    out.push_back(
        validation_case("seed " + std::to_string(s) + " jitter " + formatted(o.position_jitter),
                        CaseGroup::Seed, e, e));
  }
  return out;
}

void fill_errors(ValidationRow& row, const Targets& t) {
  const double c = row.compression.peak_stress_MPa, f = row.bending.peak_stress_MPa;
  const bool okc = row.compression.status == dem::Status::Ok;
  const bool okf = row.bending.status == dem::Status::Ok;
  // Targets as plain numbers (NaN = none); a ratio with one strength implies the other.
  double tc = t.sigma_c_MPa.value_or(kNaN), tf = t.sigma_f_MPa.value_or(kNaN);
  const double tr = t.ratio ? *t.ratio : tc / tf;
  if (std::isnan(tc) && std::isfinite(tr)) tc = tr * tf;
  if (std::isnan(tf) && std::isfinite(tr)) tf = tc / tr;
  if (okc && std::isfinite(tc)) row.err_c = c / tc - 1;
  if (okf && std::isfinite(tf)) row.err_f = f / tf - 1;
  if (okc && okf && std::isfinite(tr)) row.err_ratio = c / f / tr - 1;
  const bool okk = !row.confined || row.confined->status == dem::Status::Ok;
  if (row.confined && okk && t.sigma_confined_MPa)
    row.err_confined = row.confined->peak_stress_MPa / *t.sigma_confined_MPa - 1;
  row.ok = okc && okf && okk;
}

ValidationRow baseline_row(const Strengths& s, const Targets& targets) {
  ValidationRow row;
  row.c = {"fit (as calibrated)",
           CaseGroup::Fit,
           {},
           {},
           {}};  // a replica mean when the calibration used them
  row.compression.status = std::isfinite(s.sigma_c_MPa) ? dem::Status::Ok : dem::Status::Refused;
  row.compression.peak_stress_MPa = s.sigma_c_MPa;
  row.bending.status = std::isfinite(s.sigma_f_MPa) ? dem::Status::Ok : dem::Status::Refused;
  row.bending.peak_stress_MPa = s.sigma_f_MPa;
  if (targets.sigma_confined_MPa) {
    row.confined.emplace();
    row.confined->status =
        std::isfinite(s.sigma_confined_MPa) ? dem::Status::Ok : dem::Status::Refused;
    row.confined->peak_stress_MPa = s.sigma_confined_MPa;
  }
  fill_errors(row, targets);
  return row;
}

namespace {

// One case's runs: the scenes side by side; the confined prism (when base has it) takes the
// compression edit, as the fresh seeds' base edits do (DemForward::with_base_edits).
ValidationRow run_case(const DemForward& base, const Point& p, const ValidationCase& c,
                       const SceneRunner& runner) {
  ValidationRow row;
  row.c = c;
  if (base.has_confined()) row.confined.emplace();
  const std::size_t scenes = row.confined ? 3 : 2;
  parallel::for_each_index(scenes, 2, [&](std::size_t k) {
    const SceneKind scene = k == 0   ? SceneKind::Compression
                            : k == 1 ? SceneKind::Bending
                                     : SceneKind::Confined;
    const SceneEdit& edit = k == 1 ? c.bending : c.compression;
    SceneRun& out = k == 0 ? row.compression : k == 1 ? row.bending : *row.confined;
    out = runner ? runner(base, scene, p, edit) : base.run_scene(scene, p, edit);
  });
  return row;
}

// The mean, spread and worst of the errors of the ok rows that `in` selects.
GroupSummary summarise(const std::vector<ValidationRow>& rows, const std::string& name,
                       const std::function<bool(const ValidationRow&)>& in) {
  GroupSummary s;
  s.group = name;
  std::vector<double> ec, ef, er, ek;
  for (const ValidationRow& row : rows)
    if (in(row) && row.ok) {
      ec.push_back(row.err_c), ef.push_back(row.err_f), er.push_back(row.err_ratio);
      if (row.confined) ek.push_back(row.err_confined);
    }
  s.n = static_cast<int>(ec.size());
  auto worst = [](const std::vector<double>& v) {
    double w = v.empty() ? kNaN : 0.0;
    for (double x : v) w = std::max(w, std::abs(x));
    return w;
  };
  const EnsembleStats sc = ensemble_stats(ec), sf = ensemble_stats(ef);
  s.mean_c = sc.mean, s.mean_f = sf.mean, s.mean_ratio = ensemble_stats(er).mean;
  s.sd_c = sc.sd, s.sd_f = sf.sd;
  s.max_abs_c = worst(ec), s.max_abs_f = worst(ef);
  if (!ek.empty()) {
    const EnsembleStats sk = ensemble_stats(ek);
    s.mean_confined = sk.mean, s.sd_confined = sk.sd, s.max_abs_confined = worst(ek);
  }
  return s;
}

}  // namespace

ValidationReport run_validation(const DemForward& base, const Point& p, const Targets& targets,
                                const std::vector<ValidationCase>& cases, const ValidationLog& log,
                                const std::optional<ValidationRow>& baseline,
                                const SceneRunner& runner) {
  const auto t0 = std::chrono::steady_clock::now();
  ValidationReport r;
  r.point = p;
  int done = 0;
  if (baseline) r.rows.push_back(*baseline);
  for (const ValidationCase& c : cases) {
    ValidationRow row = run_case(base, p, c, runner);
    fill_errors(row, targets);
    if (!row.ok) ++r.failed;
    r.rows.push_back(row);
    if (log) log(row, ++done, static_cast<int>(cases.size()));
  }
  // Per group, and over every scatter-type row (the fit, time-step fractions, seeds: the
  // docs/model.md 5.4 spread of the same physics).
  std::vector<CaseGroup> order;
  for (const ValidationRow& row : r.rows)
    if (std::find(order.begin(), order.end(), row.c.group) == order.end())
      order.push_back(row.c.group);
  for (const CaseGroup g : order)
    r.groups.push_back(summarise(r.rows, to_string(g),
                                 [&](const ValidationRow& row) { return row.c.group == g; }));
  auto scatter_type = [](const ValidationRow& row) {
    const CaseGroup g = row.c.group;
    return g == CaseGroup::Fit || g == CaseGroup::DtFraction || g == CaseGroup::Seed;
  };
  int n_scatter = 0;
  for (const ValidationRow& row : r.rows) n_scatter += scatter_type(row);
  if (n_scatter > 1 && order.size() > 1)
    r.groups.push_back(summarise(r.rows, "scatter", scatter_type));
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

io::Json validation_json(const ValidationReport& r) {
  std::vector<io::Json> rows;
  for (size_t i = 0; i < r.rows.size(); ++i) {
    const ValidationRow& row = r.rows[i];
    io::Json j;
    j.add("label", row.c.label)
        .add("group", to_string(row.c.group))
        .add("overrides", row.c.overrides)
        .add("ok", row.ok)
        .add("sigma_c_MPa", row.compression.peak_stress_MPa)
        .add("sigma_f_MPa", row.bending.peak_stress_MPa)
        .add("ratio", row.compression.peak_stress_MPa / row.bending.peak_stress_MPa)
        .add("err_sigma_c", row.err_c)
        .add("err_sigma_f", row.err_f)
        .add("err_ratio", row.err_ratio)
        .add("compression_status", dem::to_string(row.compression.status))
        .add("bending_status", dem::to_string(row.bending.status))
        .add("wall_s", std::max(row.compression.wall_s, row.bending.wall_s));
    if (row.confined)
      j.add("sigma_confined_MPa", row.confined->peak_stress_MPa)
          .add("err_sigma_confined", row.err_confined)
          .add("confined_status", dem::to_string(row.confined->status))
          .add("confined_wall_s", row.confined->wall_s);
    rows.push_back(j);
  }
  std::vector<io::Json> groups;
  for (size_t i = 0; i < r.groups.size(); ++i) {
    const GroupSummary& g = r.groups[i];
    io::Json j;
    j.add("group", g.group)
        .add("n", g.n)
        .add("mean_err_sigma_c", g.mean_c)
        .add("mean_err_sigma_f", g.mean_f)
        .add("mean_err_ratio", g.mean_ratio)
        .add("sd_err_sigma_c", g.sd_c)
        .add("sd_err_sigma_f", g.sd_f)
        .add("max_abs_err_sigma_c", g.max_abs_c)
        .add("max_abs_err_sigma_f", g.max_abs_f);
    if (std::isfinite(g.mean_confined))
      j.add("mean_err_sigma_confined", g.mean_confined)
          .add("sd_err_sigma_confined", g.sd_confined)
          .add("max_abs_err_sigma_confined", g.max_abs_confined);
    groups.push_back(j);
  }
  io::Json out;
  out.add("rows", rows).add("summary", groups).add("failed", r.failed).add("wall_s", r.wall_s);
  return out;
}

std::string validation_table(const ValidationReport& r, const Targets& t) {
  // The confined prism's columns, when any row ran it (a three-target fit).
  const bool k = std::any_of(r.rows.begin(), r.rows.end(),
                             [](const ValidationRow& row) { return row.confined.has_value(); });
  std::string s;
  char buf[512];
  std::snprintf(buf, sizeof buf, "  %-34s %10s %8s %10s %8s %7s %8s", "run", "sigma_c", "err_c %",
                "sigma_f", "err_f %", "ratio", "err_r %");
  s += std::string(buf) + (k ? confined_cells("sigma_k", "err_k %") : "") + "  status\n";
  if (t.sigma_c_MPa || t.sigma_f_MPa || t.sigma_confined_MPa) {
    std::snprintf(buf, sizeof buf, "  %-34s %10s %8s %10s %8s %7s %8s", "target",
                  t.sigma_c_MPa ? formatted(*t.sigma_c_MPa).c_str() : "-", "",
                  t.sigma_f_MPa ? formatted(*t.sigma_f_MPa).c_str() : "-", "",
                  t.sigma_c_MPa && t.sigma_f_MPa
                      ? formatted(*t.sigma_c_MPa / *t.sigma_f_MPa).c_str()
                  : t.ratio ? formatted(*t.ratio).c_str()
                            : "-",
                  "");
    s += std::string(buf) +
         (k ? confined_cells(t.sigma_confined_MPa ? formatted(*t.sigma_confined_MPa) : "-", "")
            : "");
    while (s.back() == ' ') s.pop_back();
    s += "\n";
  }
  for (const ValidationRow& row : r.rows) {
    const double c = row.compression.peak_stress_MPa, f = row.bending.peak_stress_MPa;
    std::string status = row.ok ? "ok" : "";
    if (row.compression.status != dem::Status::Ok)
      status += std::string("compression ") + dem::to_string(row.compression.status) + " ";
    if (row.bending.status != dem::Status::Ok)
      status += std::string("bending ") + dem::to_string(row.bending.status) + " ";
    if (row.confined && row.confined->status != dem::Status::Ok)
      status += std::string("confined ") + dem::to_string(row.confined->status);
    while (!status.empty() && status.back() == ' ') status.pop_back();
    std::snprintf(buf, sizeof buf, "  %-34s %10s %8s %10s %8s %7s %8s", row.c.label.c_str(),
                  formatted(c).c_str(), pct(row.err_c).c_str(), formatted(f).c_str(),
                  pct(row.err_f).c_str(), row.ok ? formatted(c / f).c_str() : "-",
                  pct(row.err_ratio).c_str());
    s += buf;
    if (k)
      s += row.confined
               ? confined_cells(formatted(row.confined->peak_stress_MPa), pct(row.err_confined))
               : confined_cells("-", "-");
    s += "  " + status + "\n";
  }
  for (const GroupSummary& g : r.groups) {
    std::snprintf(buf, sizeof buf, "  %-34s ", (g.group + " summary").c_str());
    s += buf + summary_cell("err_c", g.mean_c, g.sd_c, g.max_abs_c) + ", " +
         summary_cell("err_f", g.mean_f, g.sd_f, g.max_abs_f) +
         (std::isfinite(g.mean_confined)
              ? ", " + summary_cell("err_k", g.mean_confined, g.sd_confined, g.max_abs_confined)
              : std::string()) +
         ", n " + std::to_string(g.n) + "\n";
  }
  return s;
}

io::Json validate_result_json(const ValidationResult& r) {
  const Point& p = r.point;
  io::Json params;
  params.add("sigma_n_MPa", p.sigma_n_MPa)
      .add("sigma_s_MPa", p.sigma_s_MPa)
      .add("alpha", p.alpha())
      .add("mu_b", p.mu_b);
  io::Json t;
  if (r.targets.sigma_c_MPa) t.add("sigma_c_MPa", *r.targets.sigma_c_MPa);
  if (r.targets.sigma_f_MPa) t.add("sigma_f_MPa", *r.targets.sigma_f_MPa);
  if (r.targets.ratio) t.add("ratio", *r.targets.ratio);
  if (r.targets.sigma_confined_MPa) t.add("sigma_confined_MPa", *r.targets.sigma_confined_MPa);
  io::Json j;
  j.add("parameters", params).add("targets", t).add("run_overrides", r.run_overrides);
  j.add("compression_config", r.compression_config).add("bending_config", r.bending_config);
  j.add("validation", validation_json(r.report));
  if (r.fresh) j.add("fresh_seeds", fresh_seed_json(*r.fresh));
  return j;
}

std::string validate_result_text(const ValidationResult& r, const std::string& source) {
  const Point& p = r.point;
  std::string s = "forward validation of sigma_n^b " + formatted(p.sigma_n_MPa, "%.5g") +
                  " MPa, alpha " + formatted(p.alpha()) + ", mu_b " + formatted(p.mu_b) + " (" +
                  source + ")\n";
  if (r.fresh) s += fresh_seed_text(*r.fresh);
  if (!r.report.rows.empty()) s += validation_table(r.report, r.targets);
  s += "  wall time " + formatted(r.report.wall_s, "%.1f") + " s, " +
       std::to_string(r.report.failed) + " failed\n";
  return s;
}

}  // namespace cal
