#include "calibrate/workflow/calibration_text.h"

#include <cmath>
#include <type_traits>

#include "calibrate/problem/report_text.h"

namespace cal {
namespace {

bool fitted(const CalibrationResult& r) {
  return !r.outcome.fit.parameters.empty();
}

// A number in the printf format f, or (f null) the shortest text that reads back as v.
std::string number(double v, const char* f) {
  return f ? formatted(v, f) : io::Json::number(v);
}

std::string mpa(double v, const char* f = "%.4g") {
  return shown(v, f) + " MPa";
}

// A plain value as the report writes it; "" for one it lacks (NaN, empty text or list).
std::string value_text(const CalibrationValue& v, const CalibrationText& t) {
  return std::visit(
      [&](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>)
          return x ? "yes" : "no";
        else if constexpr (std::is_same_v<T, long long>)
          return std::to_string(x);
        else if constexpr (std::is_same_v<T, double>)
          return std::isfinite(x) ? number(x, t.format) : "";
        else if constexpr (std::is_same_v<T, std::string>)
          return x;
        else {
          std::string s;
          for (const auto& e : x) {
            if constexpr (std::is_same_v<std::decay_t<decltype(e)>, double>)
              s += (s.empty() ? "" : ", ") + number(e, t.format);
            else
              s += (s.empty() ? "" : ", ") + e;
          }
          return s;
        }
      },
      v);
}

}  // namespace

std::string field_text(const CalibrationField& f, const CalibrationResult& r) {
  if (f.text.value) return f.text.value(r);
  if (!f.get) return "";
  const std::string v = value_text(f.get(r), f.text);
  return v.empty() || f.unit.empty() ? v : v + " " + std::string(f.unit);
}

std::string result_report(const CalibrationResult& r) {
  std::string title;
  io::TextLines lines;
  for (const CalibrationField& f : result_fields()) {
    const CalibrationText& t = f.text;
    if (t.label.empty() || !f.there(r)) continue;
    if (t.lines) {
      t.lines(lines, r);
      lines.end_line();
      continue;
    }
    const std::string v = field_text(f, r);
    if (v.empty()) continue;
    if (t.title) {
      title += (title.empty() ? "" : ", ") + std::string(t.label) + " " + v;
      continue;
    }
    if (!t.joins) lines.end_line();
    lines.add(t.label, v);
  }
  return title + "\n" + lines.str();
}

namespace text {

std::string targets(const CalibrationResult& r) {
  return targets_text(r.config, r.targets);
}

std::string constraint(const CalibrationResult& r) {
  return constraint_text(r.config);
}

std::string relative_error(const CalibrationResult& r) {
  if (!fitted(r)) return "";
  std::string s;
  for (const auto& [key, e] : relative_errors(r))
    s += (s.empty() ? "" : ", ") + key + " " + shown(100 * e, "%+.2f") + " %";
  return s;
}

std::string step(const CalibrationResult& r) {
  const ShapeStep& st = *r.outcome.step;
  const std::string p = to_string(st.parameter);
  return p + " " + shown(st.below_t) + " to " + shown(st.above_t) + " takes " +
         to_string(st.quantity) + " from " + shown(st.below_value) + " to " +
         shown(st.above_value) + " past the target " + shown(st.target) + " (sigma_n^b " +
         mpa(st.below_sigma_n) + " to " + mpa(st.above_sigma_n) + ")";
}

std::string first_guess(const CalibrationResult& r) {
  const Point& p = r.outcome.first_guess;
  if (!std::isfinite(p.sigma_n_MPa)) return "";  // no start phase ran
  return "sigma_n^b " + mpa(p.sigma_n_MPa, "%.5g") + ", alpha " + shown(p.alpha(), "%.5g") +
         ", mu_b " + shown(p.mu_b, "%.5g");
}

std::string uncertainty(const CalibrationResult& r) {
  const FitResult& fit = r.outcome.fit;
  std::string s = "1-sigma";
  for (size_t i = 0; i < fit.free_names.size() && i < fit.parameter_sigma.size(); ++i)
    s += (i ? ", " : " ") + fit.free_names[i] + " " + shown(fit.parameter_sigma[i]);
  return s + " at " + shown(100 * r.config.scatter, "%.3g") + " % target scatter";
}

void parameters(io::TextLines& t, const CalibrationResult& r) {
  if (!fitted(r)) return;
  const ParameterSpace space = make_space(r.config);
  const Point& p = r.outcome.fit.point;
  // The fixed parameter of a constraint says so: its value is the constraint's, not a fit.
  const auto value = [&](Param q, double v, const char* unit) {
    return shown(v, "%.5g") + unit + (space.free_index(q) < 0 ? " (fixed)" : "");
  };
  t.line("sigma_n^b", value(Param::SigmaN, p.sigma_n_MPa, " MPa"));
  t.line("alpha", value(Param::Alpha, p.alpha(), ""));
  t.add("sigma_s^b", mpa(p.sigma_s_MPa, "%.5g"));
  t.line("mu_b", value(Param::MuB, p.mu_b, ""));
}

void achieved(io::TextLines& t, const CalibrationResult& r) {
  if (!fitted(r)) return;
  const Strengths& st = r.outcome.fit.strengths;
  t.line("sigma_c", mpa(st.sigma_c_MPa));
  t.line("sigma_f", mpa(st.sigma_f_MPa));
  t.line("ratio", shown(st.sigma_c_MPa / st.sigma_f_MPa));
  if (std::isfinite(st.sigma_confined_MPa)) t.line("sigma_confined", mpa(st.sigma_confined_MPa));
  if (r.modulus) t.line("modulus", shown(r.modulus->sample_modulus_GPa) + " GPa");
  if (st.realizations > 1) t.block(ensemble_lines(st));
}

void modulus_fit(io::TextLines& t, const CalibrationResult& r) {
  const ModulusFit& m = *r.modulus;
  t.line("E (particle)", shown(m.particle_E_GPa, "%.5g") + " GPa");
  t.add("target modulus", shown(m.target_GPa) + " GPa");
  t.add("compression runs", std::to_string(m.runs.size()));
}

// The Jacobian, one row per residual.
void sensitivity(io::TextLines& t, const CalibrationResult& r) {
  const FitResult& fit = r.outcome.fit;
  t.line("sensitivity", "d(relative error)/d(parameter), condition number " +
                            shown(fit.condition_number) + " (unit box):");
  std::string rows;
  for (int i = 0; i < fit.jacobian_physical.rows(); ++i) {
    appendf(rows, "    %-8s", fit.residual_names[i].c_str());
    for (int k = 0; k < fit.jacobian_physical.cols(); ++k)
      appendf(rows, "  d/d%s %+.4g", fit.free_names[k].c_str(), fit.jacobian_physical(i, k));
    rows += "\n";
  }
  t.block(rows);
}

// The `icedem run` commands that reproduce the fitted runs.
void reproduce(io::TextLines& t, const CalibrationResult& r) {
  if (r.outcome.run_overrides.empty()) return;
  const CalibrationConfig& c = r.config;
  std::string sets;
  for (const std::string& o : r.outcome.run_overrides) sets += " --set " + o;
  // The fitted strengths are ensemble means over the same seeds.
  if (c.realizations > 1) sets += " --realizations " + std::to_string(c.realizations);
  t.line("reproduce", "icedem run " + compression_path(c) + sets);
  t.line("", "icedem run " + bending_path(c) + sets);
}

void packings(io::TextLines& t, const CalibrationResult&) {
  t.line("packings", packing_cache_text());
}

void validation(io::TextLines& t, const CalibrationResult& r) {
  t.block("forward validation (fresh runs):\n" + validation_table(*r.validation, r.targets));
}

void fresh_seeds(io::TextLines& t, const CalibrationResult& r) {
  t.block(fresh_seed_text(*r.fresh_seeds));
}

// The posterior in words.
void posterior(io::TextLines& t, const CalibrationResult& r) {
  const CalibrationPosterior& p = *r.posterior;
  const PosteriorSamples& ps = p.result.samples;
  std::string s;
  appendf(s, "posterior (target scatter %s / %s, %s; %d forward pairs, %d run now, ESS %.0f)\n",
          shown(p.options.scatter.sigma_c).c_str(), shown(p.options.scatter.sigma_f).c_str(),
          p.options.scatter.source.c_str(), p.result.evaluations, p.result.runs, ps.ess);
  for (size_t i = 0; i < p.free.size(); ++i)
    appendf(s, "  %-12s mean %.4g, sd %.3g, 95 %% interval [%.4g, %.4g]\n", p.free[i].c_str(),
            ps.mean[i], ps.sd[i], ps.q025[i], ps.q975[i]);
  const PredictiveCheck& pc = p.result.predictive;
  const auto band = [](const char* name, const auto& q) {
    return std::string(name) + " median " + shown(q.q50) + " [" + shown(q.q025) + ", " +
           shown(q.q975) + "] MPa";
  };
  s += "  predictive   " + band("sigma_c", pc.sigma_c) + ", " + band("sigma_f", pc.sigma_f) + "\n";
  if (p.targets.sigma_confined_MPa)
    s += "               " + band("sigma_confined", pc.sigma_confined) + "\n";
  t.block(s);
}

}  // namespace text
}  // namespace cal
