#include "calibrate/calibration_config.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "datasets/bohai.h"
#include "datasets/errors.h"
#include "io/config.h"

namespace cal {

namespace {

using io::ConfigError;

std::string fmt(double v, const char* f = "%.6g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

const std::vector<std::string> kParamNames = {"sigma_n_MPa", "alpha", "mu_b"};
const std::vector<std::string> kDatasets = {"", "bohai-mean", "bohai-max"};
const std::vector<std::string> kFix = {"alpha", "mu_b", "none"};
const std::vector<std::string> kStarts = {"scaling", "paper", "initial"};

// Every key of the file, in file order, with a one-line doc (to_toml writes it above the key).
struct KeyDoc {
  std::string key, doc;
};
const std::vector<KeyDoc>& key_docs() {
  static const std::vector<KeyDoc> k = {
      {"targets.dataset", "Field statistics to match: \"bohai-mean\" (sigma_c 2.56, sigma_f 1.08 MPa), \"bohai-max\" (5.98, 2.42), or \"\" (only the values below)."},
      {"targets.sigma_c_MPa", "Uniaxial compressive strength to match; 0 = not a target (or the dataset's). Allowed: >= 0 MPa."},
      {"targets.sigma_f_MPa", "Flexural strength to match; 0 = not a target (or the dataset's). Allowed: >= 0 MPa."},
      {"targets.ratio", "sigma_c / sigma_f to match; 0 = not a target (implied when both strengths are targets). Allowed: >= 0."},
      {"targets.weight_sigma_c", "Weight of the sigma_c relative error. Allowed: > 0."},
      {"targets.weight_sigma_f", "Weight of the sigma_f relative error. Allowed: > 0."},
      {"targets.weight_ratio", "Weight of the ratio relative error. Allowed: > 0."},
      {"targets.scatter", "Relative 1-sigma scatter of each target, for the parameters' uncertainty. Allowed: > 0."},
      {"scenes.compression", "Base run configuration of the compression test, relative to this file; \"\" = examples/compression.toml of the source tree."},
      {"scenes.bending", "Base run configuration of the bending test, relative to this file; \"\" = examples/bending.toml of the source tree."},
      {"scenes.set", "Overrides applied to both bases, as icedem run --set takes them, e.g. [\"compression.diameter_mm=40\"]."},
      {"scenes.section", "Section rule of both tests (docs/model.md, \"Section\"), applied to both bases after the overrides, so that sigma_c and sigma_f divide by the same kind of section: \"nominal\" | \"envelope\" | \"tributary\"."},
      {"scenes.replica_dt_fractions", "[] = one run per test and point; else every point is the mean over runs at these time-step fractions (a perfect lattice's peak jumps with tiny changes, docs/model.md 5.4), at that many times the cost. Allowed: each in (0, 1]."},
      {"constraint.fix", "Two targets cannot fix three unknowns (docs/model.md 9): fix \"alpha\" (paper: 1) or \"mu_b\" at the value below, or \"none\" ([parameters] fixed flags decide)."},
      {"constraint.value", "Value of the fixed parameter (alpha > 0, mu_b >= 0)."},
      {"parameters.sigma_n_MPa.lower", "Lower bound of the bond tensile strength sigma_n^b. Allowed: > 0 MPa."},
      {"parameters.sigma_n_MPa.upper", "Upper bound. Allowed: > lower."},
      {"parameters.sigma_n_MPa.initial", "Naive start (start = \"initial\"; Table 1: 0.74). Allowed: [lower, upper]."},
      {"parameters.sigma_n_MPa.log", "Optimise log(sigma_n^b) (strengths span decades). Allowed: true | false."},
      {"parameters.sigma_n_MPa.fixed", "Fix sigma_n^b at value instead of fitting it. Allowed: true | false."},
      {"parameters.sigma_n_MPa.value", "Value when fixed. Allowed: > 0 MPa."},
      {"parameters.alpha.lower", "Lower bound of alpha = sigma_s^b / sigma_n^b. Allowed: > 0."},
      {"parameters.alpha.upper", "Upper bound. Allowed: > lower."},
      {"parameters.alpha.initial", "Naive start (Table 1: 0.5). Allowed: [lower, upper]."},
      {"parameters.alpha.log", "Optimise log(alpha). Allowed: true | false."},
      {"parameters.alpha.fixed", "Fix alpha at value (constraint.fix = \"alpha\" does this). Allowed: true | false."},
      {"parameters.alpha.value", "Value when fixed. Allowed: > 0."},
      {"parameters.mu_b.lower", "Lower bound of the bond friction mu_b (Eq. 3). Allowed: >= 0."},
      {"parameters.mu_b.upper", "Upper bound. Allowed: > lower."},
      {"parameters.mu_b.initial", "Naive start (Table 1: 0). Allowed: [lower, upper]."},
      {"parameters.mu_b.log", "Optimise log(mu_b); needs lower > 0. Allowed: true | false."},
      {"parameters.mu_b.fixed", "Fix mu_b at value (constraint.fix = \"mu_b\" does this). Allowed: true | false."},
      {"parameters.mu_b.value", "Value when fixed. Allowed: >= 0."},
      {"method.name", "Optimiser: \"scaling\" (docs/model.md 9 root find), bobyqa, cobyla, sbplx, neldermead, direct-l, crs2, isres, esch, multistart, ceres-lm, ceres-surrogate."},
      {"method.start", "Start of the optimiser: \"scaling\" (start_evaluations iterations of the scaling method), \"paper\" (Eqs. 12-14, no run) or \"initial\" ([parameters] initial)."},
      {"method.start_evaluations", "Forward points of the scaling start (start = \"scaling\", method other than scaling). Allowed: [1, 100]."},
      {"method.max_evaluations", "Budget of forward points (each a compression and a bending run), start included; the sensitivity adds up to 4. Allowed: [1, 10000]."},
      {"method.rel_tolerance", "Converged when every relative error is below this (a perfect lattice scatters by 1-2 %, docs/model.md 5.4). Allowed: (0, 1)."},
      {"method.fd_step", "Central-difference step in the unit box (sensitivity, ceres-lm); must straddle the DEM's jumps. Allowed: (0, 0.5]."},
      {"method.secant_min_step", "Scaling method: shortest unit-box step whose secant is trusted as a slope. Allowed: (0, 0.5]."},
      {"method.threads", "Points run side by side in a difference stencil (each point runs its two tests on two threads). Allowed: [1, 64]."},
      {"method.seed", "Random seed of the stochastic global methods (crs2, isres, esch) and of multistart's Latin hypercube. Allowed: >= 0."},
      {"method.initial_step", "First step of the NLopt local methods, unit box. Allowed: (0, 0.5]."},
      {"method.global_share", "Global methods: share of the budget before the BOBYQA polish (multistart: the population, run as one batch). Allowed: (0, 1]."},
      {"method.restarts", "NLopt local methods: restarts from the best point after a natural stop. Allowed: [0, 100]."},
      {"method.sensitivity", "Jacobian, condition number and parameter sigma at the result, by central differences (2 points per free parameter). Allowed: true | false."},
      {"validate.dt_fractions", "Forward validation: rerun the fit at these time-step fractions (docs/model.md 5.4: a perfect lattice's scatter). Allowed: each in (0, 1]."},
      {"validate.speed_factors", "Forward validation: rerun with both loading speeds times these. Allowed: each > 0."},
      {"validate.diameter_factors", "Forward validation: rerun with both particle diameters times these (other particle sizes). Allowed: each in [0.25, 4]."},
      {"validate.seeds", "Forward validation: this many seeded runs with position jitter. Allowed: [0, 100]."},
      {"validate.position_jitter", "Position jitter of the seeded runs, fraction of D. Allowed: (0, 0.1]."},
      {"fitted.sigma_n_MPa", "A fitted parameter set for icedem validate (calibrate writes it into its result); 0 = none. Allowed: >= 0 MPa."},
      {"fitted.alpha", "Its alpha = sigma_s^b / sigma_n^b; 0 = none. Allowed: >= 0."},
      {"fitted.mu_b", "Its mu_b; -1 = none. Allowed: >= -1."},
  };
  return k;
}

bool known_key(const std::string& k) {
  for (const KeyDoc& d : key_docs())
    if (d.key == k) return true;
  return false;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string unknown_detail(const std::string& key) {
  std::string best;
  size_t d = 1000;
  for (const KeyDoc& k : key_docs()) {
    const size_t e = edit_distance(key, k.key);
    if (e < d) d = e, best = k.key;
  }
  // A leaf that begins another in the same section (max_evals, max_evaluations) is close too.
  const size_t dot = key.rfind('.');
  for (const KeyDoc& k : key_docs()) {
    if (d <= 4 || dot == std::string::npos || k.key.compare(0, dot + 1, key, 0, dot + 1) != 0) continue;
    const std::string leaf = key.substr(dot + 1), known = k.key.substr(dot + 1);
    if (leaf.size() >= 3 && known.compare(0, leaf.size() - 1, leaf, 0, leaf.size() - 1) == 0) best = k.key, d = 0;
  }
  std::string s = "unknown key";
  if (d <= 4) s += " (did you mean " + best + "?)";
  return s + "; the known keys are in examples/calibrate.toml";
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Reads typed values with errors naming file, key, line and column.
struct Reader {
  const toml::table& root;
  std::string file;

  const toml::node* find(const std::string& dotted) const {
    const toml::node* n = &root;
    size_t start = 0;
    while (n) {
      const size_t dot = dotted.find('.', start);
      const std::string part = dotted.substr(start, dot == std::string::npos ? dot : dot - start);
      const toml::table* t = n->as_table();
      n = t ? t->get(part) : nullptr;
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    return n;
  }
  ConfigError error(const toml::node& n, const std::string& key, const std::string& detail) const {
    return ConfigError(file, key, detail, static_cast<int>(n.source().begin.line),
                       static_cast<int>(n.source().begin.column));
  }
  void number(const std::string& key, double& out) const {
    if (const toml::node* n = find(key)) {
      if (!n->is_number()) throw error(*n, key, "expected a number");
      out = n->is_integer() ? static_cast<double>(n->as_integer()->get()) : n->as_floating_point()->get();
      if (!std::isfinite(out)) throw error(*n, key, "must be finite");
    }
  }
  void integer(const std::string& key, int& out) const {
    if (const toml::node* n = find(key)) {
      if (!n->is_integer()) throw error(*n, key, "expected an integer");
      const auto v = n->as_integer()->get();
      if (v < -1000000000 || v > 1000000000) throw error(*n, key, "integer out of range");
      out = static_cast<int>(v);
    }
  }
  void boolean(const std::string& key, bool& out) const {
    if (const toml::node* n = find(key)) {
      if (!n->is_boolean()) throw error(*n, key, "expected true or false");
      out = n->as_boolean()->get();
    }
  }
  void string(const std::string& key, std::string& out) const {
    if (const toml::node* n = find(key)) {
      if (!n->is_string()) throw error(*n, key, "expected a string");
      out = n->as_string()->get();
    }
  }
  void strings(const std::string& key, std::vector<std::string>& out) const {
    if (const toml::node* n = find(key)) {
      const toml::array* a = n->as_array();
      if (!a) throw error(*n, key, "expected an array of strings");
      out.clear();
      for (const toml::node& e : *a) {
        if (!e.is_string()) throw error(e, key, "expected an array of strings");
        out.push_back(e.as_string()->get());
      }
    }
  }
  void numbers(const std::string& key, std::vector<double>& out) const {
    if (const toml::node* n = find(key)) {
      const toml::array* a = n->as_array();
      if (!a) throw error(*n, key, "expected an array of numbers");
      out.clear();
      for (const toml::node& e : *a) {
        if (!e.is_number()) throw error(e, key, "expected an array of numbers");
        out.push_back(e.is_integer() ? static_cast<double>(e.as_integer()->get())
                                     : e.as_floating_point()->get());
      }
    }
  }
};

// Every leaf key of the document (sections and parameter tables descended).
void leaf_keys(const toml::table& t, const std::string& prefix,
               std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const bool descend = node.is_table() && (prefix.empty() || prefix == "parameters");
    if (descend)
      leaf_keys(*node.as_table(), key, out);
    else
      out.push_back({key, &node});
  }
}

void read_param(const Reader& r, const std::string& name, ParamEntry& p) {
  const std::string s = "parameters." + name + ".";
  r.number(s + "lower", p.lower);
  r.number(s + "upper", p.upper);
  r.number(s + "initial", p.initial);
  r.boolean(s + "log", p.log);
  r.boolean(s + "fixed", p.fixed);
  r.number(s + "value", p.value);
}

const ParamEntry& entry(const CalibrationConfig& c, const std::string& name) {
  if (name == "sigma_n_MPa") return c.sigma_n;
  if (name == "alpha") return c.alpha;
  return c.mu_b;
}

bool one_of(const std::string& v, const std::vector<std::string>& allowed) {
  return std::find(allowed.begin(), allowed.end(), v) != allowed.end();
}

std::string allowed(const std::vector<std::string>& v) {
  std::vector<std::string> q;
  for (const std::string& s : v) q.push_back(quote(s));
  return join(q, " | ");
}

std::string toml_number(double v) {
  std::string s = round_trip(v);
  return s;
}

std::string toml_numbers(const std::vector<double>& v) {
  std::vector<std::string> s;
  for (double x : v) s.push_back(toml_number(x));
  return "[" + join(s) + "]";
}

std::string toml_strings(const std::vector<std::string>& v) {
  std::vector<std::string> s;
  for (const std::string& x : v) s.push_back(quote(x));
  return "[" + join(s) + "]";
}

// The unit vector's value of free parameter i, and an initial value that maps back to it
// exactly (so that an optimiser started there hits the cache instead of re-running the
// point an ulp away).
double exact_initial(const ParameterSpace& s, int i, double u) {
  const double v = s.to_physical(i, u);
  double up = v, down = v;
  if (s.to_physical(i, s.to_unit(i, v)) == v) return v;
  for (int k = 0; k < 64; ++k) {
    up = std::nextafter(up, INFINITY);
    down = std::nextafter(down, -INFINITY);
    if (up <= s.free_spec(i).upper && s.to_physical(i, s.to_unit(i, up)) == v) return up;
    if (down >= s.free_spec(i).lower && s.to_physical(i, s.to_unit(i, down)) == v) return down;
  }
  return v;  // no exact preimage: the optimiser's first point runs once more
}

// The space with its initial point at unit coordinates u.
ParameterSpace space_starting_at(const ParameterSpace& s, const std::vector<double>& u) {
  std::vector<ParamSpec> specs = s.specs();
  int k = 0;
  for (ParamSpec& p : specs) {
    if (p.fixed) continue;
    p.initial = exact_initial(s, k, u.at(k));
    ++k;
  }
  return ParameterSpace(specs);
}

}  // namespace

Point CalibrationConfig::fitted_point() const {
  return {fitted_sigma_n, fitted_alpha * fitted_sigma_n, fitted_mu_b};
}

void CalibrationConfig::validate() const {
  const std::string& f = file.empty() ? std::string("calibration") : file;
  auto bad = [&](const std::string& key, const std::string& detail) {
    throw ConfigError(f, key, detail);
  };
  if (!one_of(dataset, kDatasets))
    bad("targets.dataset", quote(dataset) + " is not allowed (allowed: " + allowed(kDatasets) + ")");
  if (sigma_c_MPa < 0) bad("targets.sigma_c_MPa", fmt(sigma_c_MPa) + " must be >= 0 (0 = none)");
  if (sigma_f_MPa < 0) bad("targets.sigma_f_MPa", fmt(sigma_f_MPa) + " must be >= 0 (0 = none)");
  if (ratio < 0) bad("targets.ratio", fmt(ratio) + " must be >= 0 (0 = none)");
  if (!(weight_sigma_c > 0)) bad("targets.weight_sigma_c", fmt(weight_sigma_c) + " must be > 0");
  if (!(weight_sigma_f > 0)) bad("targets.weight_sigma_f", fmt(weight_sigma_f) + " must be > 0");
  if (!(weight_ratio > 0)) bad("targets.weight_ratio", fmt(weight_ratio) + " must be > 0");
  if (!(scatter > 0)) bad("targets.scatter", fmt(scatter) + " must be > 0");
  if (!one_of(section, io::section_rule_names()))
    bad("scenes.section", quote(section) + " is not allowed (allowed: " + allowed(io::section_rule_names()) + ")");
  if (!one_of(fix, kFix))
    bad("constraint.fix", quote(fix) + " is not allowed (allowed: " + allowed(kFix) + ")");
  if (fix == "alpha" && !(fix_value > 0)) bad("constraint.value", "alpha = " + fmt(fix_value) + " must be > 0");
  if (fix == "mu_b" && !(fix_value >= 0)) bad("constraint.value", "mu_b = " + fmt(fix_value) + " must be >= 0");
  for (const std::string& n : kParamNames) {
    const ParamEntry& p = entry(*this, n);
    const std::string s = "parameters." + n + ".";
    const double floor = n == "mu_b" ? 0.0 : 0.0;
    const bool strict = n != "mu_b";  // strengths and alpha are > 0, friction >= 0
    auto below = [&](double v) { return strict ? !(v > floor) : !(v >= floor); };
    if (p.fixed) {
      if (below(p.value)) bad(s + "value", fmt(p.value) + (strict ? " must be > 0" : " must be >= 0"));
      continue;
    }
    if (below(p.lower)) bad(s + "lower", fmt(p.lower) + (strict ? " must be > 0" : " must be >= 0"));
    if (!(p.upper > p.lower)) bad(s + "upper", fmt(p.upper) + " must be > lower = " + fmt(p.lower));
    if (!(p.initial >= p.lower && p.initial <= p.upper))
      bad(s + "initial", fmt(p.initial) + " is outside [" + fmt(p.lower) + ", " + fmt(p.upper) + "]");
    if (p.log && !(p.lower > 0)) bad(s + "log", "log scale needs lower > 0 (lower = " + fmt(p.lower) + ")");
  }
  const auto methods = calibration_methods();
  if (!one_of(method, methods))
    bad("method.name", quote(method) + " is unknown (allowed: " + join(methods) + ")");
  if (!one_of(start, kStarts))
    bad("method.start", quote(start) + " is not allowed (allowed: " + allowed(kStarts) + ")");
  if (start_evaluations < 1 || start_evaluations > 100)
    bad("method.start_evaluations", std::to_string(start_evaluations) + " must be in [1, 100]");
  if (max_evaluations < 1 || max_evaluations > 10000)
    bad("method.max_evaluations", std::to_string(max_evaluations) + " must be in [1, 10000]");
  if (!(rel_tolerance > 0 && rel_tolerance < 1))
    bad("method.rel_tolerance", fmt(rel_tolerance) + " must be in (0, 1)");
  if (!(fd_step > 0 && fd_step <= 0.5)) bad("method.fd_step", fmt(fd_step) + " must be in (0, 0.5]");
  if (!(secant_min_step > 0 && secant_min_step <= 0.5))
    bad("method.secant_min_step", fmt(secant_min_step) + " must be in (0, 0.5]");
  if (threads < 1 || threads > 64) bad("method.threads", std::to_string(threads) + " must be in [1, 64]");
  if (seed < 0) bad("method.seed", std::to_string(seed) + " must be >= 0");
  if (!(initial_step > 0 && initial_step <= 0.5))
    bad("method.initial_step", fmt(initial_step) + " must be in (0, 0.5]");
  if (!(global_share > 0 && global_share <= 1))
    bad("method.global_share", fmt(global_share) + " must be in (0, 1]");
  if (restarts < 0 || restarts > 100) bad("method.restarts", std::to_string(restarts) + " must be in [0, 100]");
  for (double x : dt_fractions)
    if (!(x > 0 && x <= 1)) bad("validate.dt_fractions", fmt(x) + " must be in (0, 1]");
  for (double x : replica_dt_fractions)
    if (!(x > 0 && x <= 1)) bad("scenes.replica_dt_fractions", fmt(x) + " must be in (0, 1]");
  for (double x : speed_factors)
    if (!(x > 0 && x <= 100)) bad("validate.speed_factors", fmt(x) + " must be in (0, 100]");
  for (double x : diameter_factors)
    if (!(x >= 0.25 && x <= 4)) bad("validate.diameter_factors", fmt(x) + " must be in [0.25, 4]");
  if (seeds < 0 || seeds > 100) bad("validate.seeds", std::to_string(seeds) + " must be in [0, 100]");
  if (!(position_jitter > 0 && position_jitter <= 0.1))
    bad("validate.position_jitter", fmt(position_jitter) + " must be in (0, 0.1]");
  if (fitted_sigma_n < 0) bad("fitted.sigma_n_MPa", fmt(fitted_sigma_n) + " must be >= 0 (0 = none)");
  if (fitted_alpha < 0) bad("fitted.alpha", fmt(fitted_alpha) + " must be >= 0 (0 = none)");
  if (fitted_mu_b < -1) bad("fitted.mu_b", fmt(fitted_mu_b) + " must be >= 0 (-1 = none)");
}

CalibrationConfig parse_calibration(const toml::table& t, const std::string& file) {
  // Unknown keys first, all at once, each with its line.
  std::vector<std::pair<std::string, const toml::node*>> leaves;
  leaf_keys(t, "", leaves);
  std::vector<std::string> unknown;
  const toml::node* first = nullptr;
  for (const auto& [key, node] : leaves)
    if (!known_key(key)) {
      unknown.push_back(key + " (line " + std::to_string(node->source().begin.line) + "): " +
                        unknown_detail(key));
      if (!first) first = node;
    }
  if (unknown.size() == 1)
    throw ConfigError(file, leaves.empty() ? "" : unknown.front().substr(0, unknown.front().find(' ')),
                      unknown_detail(unknown.front().substr(0, unknown.front().find(' '))),
                      static_cast<int>(first->source().begin.line),
                      static_cast<int>(first->source().begin.column));
  if (!unknown.empty())
    throw ConfigError(file, "", std::to_string(unknown.size()) + " unknown keys: " + join(unknown, "; "));
  // A section given as a value, e.g. targets = 2.5.
  for (const char* s : {"targets", "scenes", "constraint", "parameters", "method", "validate", "fitted"})
    if (const toml::node* n = t.get(s); n && !n->is_table())
      throw ConfigError(file, s, std::string("expected a table [") + s + "]");

  CalibrationConfig c;
  c.file = file;
  const Reader r{t, file};
  r.string("targets.dataset", c.dataset);
  r.number("targets.sigma_c_MPa", c.sigma_c_MPa);
  r.number("targets.sigma_f_MPa", c.sigma_f_MPa);
  r.number("targets.ratio", c.ratio);
  r.number("targets.weight_sigma_c", c.weight_sigma_c);
  r.number("targets.weight_sigma_f", c.weight_sigma_f);
  r.number("targets.weight_ratio", c.weight_ratio);
  r.number("targets.scatter", c.scatter);
  r.string("scenes.compression", c.compression);
  r.string("scenes.bending", c.bending);
  r.strings("scenes.set", c.set);
  r.string("scenes.section", c.section);
  r.numbers("scenes.replica_dt_fractions", c.replica_dt_fractions);
  r.string("constraint.fix", c.fix);
  r.number("constraint.value", c.fix_value);
  read_param(r, "sigma_n_MPa", c.sigma_n);
  read_param(r, "alpha", c.alpha);
  read_param(r, "mu_b", c.mu_b);
  r.string("method.name", c.method);
  r.string("method.start", c.start);
  r.integer("method.start_evaluations", c.start_evaluations);
  r.integer("method.max_evaluations", c.max_evaluations);
  r.number("method.rel_tolerance", c.rel_tolerance);
  r.number("method.fd_step", c.fd_step);
  r.number("method.secant_min_step", c.secant_min_step);
  r.integer("method.threads", c.threads);
  r.integer("method.seed", c.seed);
  r.number("method.initial_step", c.initial_step);
  r.number("method.global_share", c.global_share);
  r.integer("method.restarts", c.restarts);
  r.boolean("method.sensitivity", c.sensitivity);
  r.numbers("validate.dt_fractions", c.dt_fractions);
  r.numbers("validate.speed_factors", c.speed_factors);
  r.numbers("validate.diameter_factors", c.diameter_factors);
  r.integer("validate.seeds", c.seeds);
  r.number("validate.position_jitter", c.position_jitter);
  r.number("fitted.sigma_n_MPa", c.fitted_sigma_n);
  r.number("fitted.alpha", c.fitted_alpha);
  r.number("fitted.mu_b", c.fitted_mu_b);
  c.validate();
  return c;
}

CalibrationConfig load_calibration(const std::string& path) {
  return parse_calibration(io::read_toml_file(path), path);
}

std::string to_toml(const CalibrationConfig& c) {
  std::map<std::string, std::string> v;
  v["targets.dataset"] = quote(c.dataset);
  v["targets.sigma_c_MPa"] = toml_number(c.sigma_c_MPa);
  v["targets.sigma_f_MPa"] = toml_number(c.sigma_f_MPa);
  v["targets.ratio"] = toml_number(c.ratio);
  v["targets.weight_sigma_c"] = toml_number(c.weight_sigma_c);
  v["targets.weight_sigma_f"] = toml_number(c.weight_sigma_f);
  v["targets.weight_ratio"] = toml_number(c.weight_ratio);
  v["targets.scatter"] = toml_number(c.scatter);
  v["scenes.compression"] = quote(c.compression);
  v["scenes.bending"] = quote(c.bending);
  v["scenes.set"] = toml_strings(c.set);
  v["scenes.section"] = quote(c.section);
  v["scenes.replica_dt_fractions"] = toml_numbers(c.replica_dt_fractions);
  v["constraint.fix"] = quote(c.fix);
  v["constraint.value"] = toml_number(c.fix_value);
  for (const std::string& n : kParamNames) {
    const ParamEntry& p = entry(c, n);
    const std::string s = "parameters." + n + ".";
    v[s + "lower"] = toml_number(p.lower);
    v[s + "upper"] = toml_number(p.upper);
    v[s + "initial"] = toml_number(p.initial);
    v[s + "log"] = p.log ? "true" : "false";
    v[s + "fixed"] = p.fixed ? "true" : "false";
    v[s + "value"] = toml_number(p.value);
  }
  v["method.name"] = quote(c.method);
  v["method.start"] = quote(c.start);
  v["method.start_evaluations"] = std::to_string(c.start_evaluations);
  v["method.max_evaluations"] = std::to_string(c.max_evaluations);
  v["method.rel_tolerance"] = toml_number(c.rel_tolerance);
  v["method.fd_step"] = toml_number(c.fd_step);
  v["method.secant_min_step"] = toml_number(c.secant_min_step);
  v["method.threads"] = std::to_string(c.threads);
  v["method.seed"] = std::to_string(c.seed);
  v["method.initial_step"] = toml_number(c.initial_step);
  v["method.global_share"] = toml_number(c.global_share);
  v["method.restarts"] = std::to_string(c.restarts);
  v["method.sensitivity"] = c.sensitivity ? "true" : "false";
  v["validate.dt_fractions"] = toml_numbers(c.dt_fractions);
  v["validate.speed_factors"] = toml_numbers(c.speed_factors);
  v["validate.diameter_factors"] = toml_numbers(c.diameter_factors);
  v["validate.seeds"] = std::to_string(c.seeds);
  v["validate.position_jitter"] = toml_number(c.position_jitter);
  v["fitted.sigma_n_MPa"] = toml_number(c.fitted_sigma_n);
  v["fitted.alpha"] = toml_number(c.fitted_alpha);
  v["fitted.mu_b"] = toml_number(c.fitted_mu_b);

  std::string out;
  std::string section;
  for (const KeyDoc& d : key_docs()) {
    const size_t dot = d.key.rfind('.');
    const std::string sec = d.key.substr(0, dot), key = d.key.substr(dot + 1);
    if (sec != section) {
      out += (out.empty() ? "" : "\n") + std::string("[") + sec + "]\n";
      section = sec;
    }
    // One comment line per doc, wrapped at about 98 columns.
    std::string line = "#";
    std::string word;
    auto flush_word = [&] {
      if (word.empty()) return;
      if (line.size() + 1 + word.size() > 98) {
        out += line + "\n";
        line = "#";
      }
      line += " " + word;
      word.clear();
    };
    for (char ch : d.doc) {
      if (ch == ' ')
        flush_word();
      else
        word += ch;
    }
    flush_word();
    out += line + "\n" + key + " = " + v.at(d.key) + "\n";
  }
  return out;
}

std::vector<std::string> calibration_methods() {
  std::vector<std::string> m = {"scaling"};
  for (const std::string& x : fit_methods()) m.push_back(x);
  return m;
}

Targets make_targets(const CalibrationConfig& c) {
  Targets t;
  if (!c.dataset.empty()) {
    try {
      const datasets::TargetIce ice = datasets::load_target(c.dataset);
      t.sigma_c_MPa = ice.sigma_c_MPa;
      t.sigma_f_MPa = ice.sigma_f_MPa;
    } catch (const datasets::DatasetError& e) {
      throw ConfigError(c.file.empty() ? "calibration" : c.file, "targets.dataset", e.what());
    }
  }
  if (c.sigma_c_MPa > 0) t.sigma_c_MPa = c.sigma_c_MPa;
  if (c.sigma_f_MPa > 0) t.sigma_f_MPa = c.sigma_f_MPa;
  if (c.ratio > 0) t.ratio = c.ratio;
  t.w_c = c.weight_sigma_c;
  t.w_f = c.weight_sigma_f;
  t.w_ratio = c.weight_ratio;
  return t;
}

ParameterSpace make_space(const CalibrationConfig& c) {
  std::vector<ParamSpec> specs;
  for (const std::string& n : kParamNames) {
    const ParamEntry& p = entry(c, n);
    ParamSpec s;
    s.name = n;
    s.lower = p.lower;
    s.upper = p.upper;
    s.initial = p.initial;
    s.log_scale = p.log;
    s.fixed = p.fixed;
    s.value = p.value;
    if (c.fix == n) s.fixed = true, s.value = c.fix_value;
    specs.push_back(s);
  }
  return ParameterSpace(specs);
}

namespace {
std::string resolve_scene_path(const CalibrationConfig& c, const std::string& p,
                               const std::string& fallback) {
  if (p.empty()) return fallback;
  const std::filesystem::path path(p);
  if (path.is_absolute() || c.file.empty()) return path.string();
  return (std::filesystem::path(c.file).parent_path() / path).lexically_normal().string();
}
}  // namespace

std::string compression_path(const CalibrationConfig& c) {
  return resolve_scene_path(c, c.compression, default_compression_path());
}
std::string bending_path(const CalibrationConfig& c) {
  return resolve_scene_path(c, c.bending, default_bending_path());
}

std::vector<std::string> scene_overrides(const CalibrationConfig& c) {
  std::vector<std::string> o = c.set;
  for (const std::string& s : io::section_overrides(c.section)) o.push_back(s);
  return o;
}

DemForward make_forward(const CalibrationConfig& c) {
  const std::vector<std::string> o = scene_overrides(c);
  return DemForward({compression_path(c), o}, {bending_path(c), o}, c.replica_dt_fractions);
}

std::string problem_text(const CalibrationConfig& c, const DemForward& forward) {
  const Targets t = make_targets(c);
  std::string s = "[targets]\n";
  auto opt = [](const std::optional<double>& v) { return v ? round_trip(*v) : std::string("none"); };
  s += "sigma_c_MPa = " + opt(t.sigma_c_MPa) + "\nsigma_f_MPa = " + opt(t.sigma_f_MPa) +
       "\nratio = " + opt(t.ratio) + "\nweights = " + round_trip(t.w_c) + " " +
       round_trip(t.w_f) + " " + round_trip(t.w_ratio) + "\n[space]\n";
  const ParameterSpace space = make_space(c);
  for (const ParamSpec& p : space.specs()) {
    s += p.name + (p.fixed ? " fixed " + round_trip(p.value)
                           : " [" + round_trip(p.lower) + ", " + round_trip(p.upper) + "]" +
                                 (p.log_scale ? " log" : "")) +
         "\n";
  }
  return s + forward.resolved_text();
}

// ---------------------------------------------------------------------------------------------
// run_calibration

namespace {

using Clock = std::chrono::steady_clock;

std::string describe(const Evaluation& e, const std::vector<std::string>& names) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "#%d sigma_n %.5g MPa, alpha %.4g, mu_b %.4g", e.index,
                e.point.sigma_n_MPa, e.point.alpha(), e.point.mu_b);
  std::string s = buf;
  if (!e.ok) return s + " -> rejected: " + e.strengths.message;
  std::snprintf(buf, sizeof buf, " -> sigma_c %.4g, sigma_f %.4g MPa, ratio %.4g;",
                e.strengths.sigma_c_MPa, e.strengths.sigma_f_MPa,
                e.strengths.sigma_c_MPa / e.strengths.sigma_f_MPa);
  s += buf;
  for (size_t i = 0; i < names.size() && i < e.residuals.size(); ++i)
    s += " " + names[i] + " " + fmt(100 * e.residuals[i], "%+.2f") + " %";
  std::snprintf(buf, sizeof buf, " (%.1f s)", e.wall_s);
  return s + buf;
}

// The free shape parameter (mu_b or alpha) of a space, -1 if none.
int shape_index(const ParameterSpace& s) {
  const auto n = s.free_names();
  for (size_t i = 0; i < n.size(); ++i)
    if (n[i] == "mu_b" || n[i] == "alpha") return static_cast<int>(i);
  return -1;
}

}  // namespace

std::string converged_reason(const Targets& t, const Strengths& s, double tol) {
  const double implied = s.sigma_c_MPa / s.sigma_f_MPa;
  std::vector<std::string> names, errors;
  if (t.sigma_c_MPa) names.push_back("sigma_c"), errors.push_back(fmt(100 * (s.sigma_c_MPa / *t.sigma_c_MPa - 1), "%+.2f") + " %");
  if (t.sigma_f_MPa) names.push_back("sigma_f"), errors.push_back(fmt(100 * (s.sigma_f_MPa / *t.sigma_f_MPa - 1), "%+.2f") + " %");
  if (t.ratio) names.push_back("the ratio sigma_c / sigma_f"), errors.push_back(fmt(100 * (implied / *t.ratio - 1), "%+.2f") + " %");
  auto list = [](const std::vector<std::string>& v) {
    std::string r;
    for (size_t i = 0; i < v.size(); ++i) r += (i == 0 ? "" : i + 1 == v.size() ? " and " : ", ") + v[i];
    return r;
  };
  const bool weighted = t.w_c != 1 || t.w_f != 1 || t.w_ratio != 1;
  std::string r = (names.size() == 1 ? names[0] + " is" : list(names) + " are") + " within " +
                  fmt(100 * tol, "%.3g") + " % of " + (names.size() == 1 ? "its target" : "their targets") +
                  (weighted ? " (weighted errors)" : "") + " (" + join(errors) + ")";
  // The ratio two strength targets imply is not a target of its own: their errors add in it.
  if (t.sigma_c_MPa && t.sigma_f_MPa && !t.ratio)
    r += "; the ratio sigma_c / sigma_f they imply (" + fmt(*t.sigma_c_MPa / *t.sigma_f_MPa, "%.4g") + ") is " +
         fmt(100 * (implied / (*t.sigma_c_MPa / *t.sigma_f_MPa) - 1), "%+.2f") +
         " % off, not a target (the two errors add in it)";
  return r;
}

CalibrationOutcome run_calibration(const CalibrationConfig& c, const DemForward& forward,
                                   JournalFile* journal, const CalibrationLog& log,
                                   const BatchExecutor& executor) {
  const auto t0 = Clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  const Targets targets = make_targets(c);
  std::string error;
  if (!targets.IsValid(&error))
    throw ConfigError(c.file.empty() ? "calibration" : c.file, "targets",
                      error + " (give --target, --sigma-c, --sigma-f or --ratio)");
  const ParameterSpace space = make_space(c);
  if (!space.IsValid(&error)) throw ConfigError(c.file.empty() ? "calibration" : c.file, "parameters", error);

  CalibrationOutcome out;
  out.method = c.method;
  out.start = c.start;
  out.identifiable = identifiable(space, targets);
  out.fit.identifiability = identifiability_report(space, targets);
  out.fit.identifiable = out.identifiable;
  out.fit.free_names = space.free_names();
  out.fit.residual_names = targets.names();
  if (!out.identifiable) {
    out.status = "not_identifiable";
    out.reason = out.fit.identifiability;
    return out;
  }
  if (c.method == "scaling" && !scaling_applicable(space, targets, &error))
    throw ConfigError(c.file.empty() ? "calibration" : c.file, "method.name",
                      "scaling cannot solve this problem: " + error);

  // Journal rows of an earlier run: every one is a cache hit from now on.
  const std::vector<Evaluation> previous = journal ? journal->evaluations() : std::vector<Evaluation>{};
  std::map<int, double> elapsed_at;  // evaluation index -> seconds into this calibration
  std::mutex elapsed_mutex;
  for (const Evaluation& e : previous) elapsed_at[e.index] = 0.0;  // cost nothing this time
  if (!previous.empty() && log)
    log("resuming from " + journal->path() + ": " + std::to_string(previous.size()) +
        " evaluations journalled, reused from the cache");
  std::string phase = "start";
  const std::vector<std::string> names = targets.names();
  const Journal on_run = [&](const Evaluation& e) {
    const double t = seconds();
    {
      std::lock_guard lock(elapsed_mutex);
      elapsed_at[e.index] = t;
    }
    if (journal) journal->append(e, t);
    if (log) log("[" + phase + "] " + describe(e, names));
  };
  auto set_phase = [&](const std::string& p) {
    phase = p;
    if (journal) journal->set_phase(p);
  };

  const Forward f = forward.forward();
  const double tol = c.rel_tolerance;
  Objective a(f, space, targets, on_run);
  if (executor) a.set_executor(executor);
  a.preload(previous);

  // Start phase.
  ScalingResult sres;
  bool start_done = false;  // the start phase solved the problem (or is the method)
  std::vector<double> start_unit = space.initial_unit();
  if (c.method == "scaling" || c.start == "scaling") {
    set_phase(c.method == "scaling" ? "scaling" : "start");
    ScalingOptions so;
    so.max_evaluations = c.method == "scaling" ? c.max_evaluations
                                               : std::min(c.start_evaluations, c.max_evaluations);
    so.rel_tolerance = tol;
    so.secant_min_step = c.secant_min_step;
    so.paper_guess = c.start != "initial";
    std::string why;
    if (scaling_applicable(space, targets, &why)) {
      sres = scaling_solve(a, so);
      out.first_guess = sres.first_guess;
      if (const auto b = a.best()) start_unit = b->unit;
      start_done = c.method == "scaling" || sres.converged;
    } else if (log) {
      log("start: the scaling start does not apply (" + why + "); starting from [parameters] initial");
    }
  } else if (c.start == "paper") {
    out.first_guess = paper_first_guess(space, targets);
    start_unit = space.to_unit(out.first_guess);
  } else {
    out.first_guess = space.resolve(start_unit);
  }
  out.start_evaluations = a.runs();

  // Search phase: the optimiser from the start point, sharing the cache.
  FitOptions fo;
  fo.method = c.method == "scaling" ? "bobyqa" : c.method;
  fo.rel_tolerance = tol;
  fo.fd_step = c.fd_step;
  fo.threads = c.threads;
  fo.seed = static_cast<unsigned>(c.seed);
  fo.initial_step = c.initial_step;
  fo.global_share = c.global_share;
  fo.restarts = c.restarts;
  fo.scatter = c.scatter;
  fo.sensitivity = false;
  std::vector<Evaluation> seen = previous;
  for (const Evaluation& e : a.history()) seen.push_back(e);
  std::vector<Evaluation> visited = a.history();
  std::optional<Evaluation> best = a.best();
  std::string search_reason;
  if (!start_done) {
    set_phase("search");
    Objective b(f, space_starting_at(space, start_unit), targets, on_run);
    if (executor) b.set_executor(executor);
    b.preload(seen);
    fo.max_evaluations = std::max(1, c.max_evaluations - a.visited());
    const FitResult r = fit(b, fo);
    search_reason = r.stop_reason;
    out.search_evaluations = b.runs();
    for (const Evaluation& e : b.history()) {
      seen.push_back(e);
      if (std::none_of(visited.begin(), visited.end(), [&](const Evaluation& v) { return v.point == e.point; }))
        visited.push_back(e);
    }
    if (const auto bb = b.best(); bb && (!best || bb->cost < best->cost)) best = bb;
  }
  std::sort(visited.begin(), visited.end(), [](const auto& x, const auto& y) { return x.index < y.index; });
  out.evaluations = out.start_evaluations + out.search_evaluations;
  out.reused = static_cast<int>(std::count_if(visited.begin(), visited.end(), [&](const Evaluation& e) {
    return std::any_of(previous.begin(), previous.end(), [&](const Evaluation& p) { return p.point == e.point; });
  }));
  out.wall_s = seconds();
  for (size_t i = 0; i < visited.size(); ++i)
    if (visited[i].ok && within_tolerance(visited[i].residuals, tol)) {
      out.evaluations_to_tolerance = static_cast<int>(i) + 1;
      out.wall_to_tolerance = elapsed_at.count(visited[i].index) ? elapsed_at[visited[i].index] : 0.0;
      break;
    }
  out.history = visited;

  // The result, with its sensitivity (a one-point fit at the best point, a cache hit: fit()'s
  // own Jacobian, condition number and Gauss-Newton uncertainty).
  if (best && !c.sensitivity) {
    out.fit.point = best->point;
    out.fit.parameters = ParameterSpace::named(best->point);
    out.fit.strengths = best->strengths;
    out.fit.residuals = best->residuals;
    out.fit.cost = best->cost;
    out.fit.unit = best->unit;
    out.fit.method = c.method;
    out.fit.evaluations = out.evaluations;
    out.fit.history = visited;
    out.fit.wall_s = out.wall_s;
  } else if (best) {
    set_phase("sensitivity");
    Objective s(f, space_starting_at(space, best->unit), targets, on_run);
    if (executor) s.set_executor(executor);
    s.preload(seen);
    // ceres-surrogate evaluates its start first and exactly (BOBYQA would move a start closer
    // than its first step to a bound); with a budget of one point it stops there.
    FitOptions so = fo;
    so.method = "ceres-surrogate";
    so.max_evaluations = 1;
    so.sensitivity = c.sensitivity;
    FitResult r = fit(s, so);
    out.sensitivity_evaluations = s.runs();
    r.evaluations = out.evaluations;
    r.method = c.method;
    r.history = visited;
    out.fit = r;
    if (r.point == best->point) {
      out.fit.wall_s = out.wall_s;
    } else {
      // No exact preimage of the best point: report the best point itself.
      out.fit.point = best->point;
      out.fit.parameters = ParameterSpace::named(best->point);
      out.fit.strengths = best->strengths;
      out.fit.residuals = best->residuals;
      out.fit.cost = best->cost;
      out.fit.unit = best->unit;
    }
  }
  out.total_wall_s = seconds();

  // The verdict.
  out.fit.converged = best && within_tolerance(best->residuals, tol);
  out.feasible = out.fit.converged;
  if (!best) {
    out.status = "failed";
    out.reason = "no forward run succeeded";
    out.reachable = false;
  } else if (out.feasible) {
    out.status = "converged";
    out.reason = converged_reason(targets, best->strengths, tol);
  } else if (c.method == "scaling" || (sres.stop_reason == "unreachable")) {
    out.status = sres.stop_reason == "converged" ? "max_evaluations" : sres.stop_reason;
    out.reachable = sres.reachable;
    out.step = sres.step;
    out.reason = !sres.reason.empty() ? sres.reason
                                      : "not converged (" + sres.stop_reason + ") within " +
                                            std::to_string(c.max_evaluations) + " evaluations";
  } else {
    out.status = search_reason.find("max_evaluations") != std::string::npos ? "max_evaluations"
                                                                            : "not_converged";
    out.reason = "not converged: " + search_reason;
    // A shape parameter at a bound whose ratio error points outwards: out of reach.
    const int i = shape_index(space);
    if (i >= 0 && best->residuals.size() >= 2 && targets.sigma_c_MPa && targets.sigma_f_MPa) {
      const double u = best->unit.at(i);
      const double shape = best->residuals[0] - best->residuals[1];  // ~ ratio error
      const bool at_upper = u > 1 - 1e-3, at_lower = u < 1e-3;
      if ((at_upper || at_lower) && out.fit.jacobian.cols() > i) {
        const double slope = out.fit.jacobian(0, i) - out.fit.jacobian(1, i);
        const double du = -shape / slope;  // Newton step on the ratio error
        if ((at_upper && du > 0) || (at_lower && du < 0)) {
          out.reachable = false;
          out.status = "unreachable";
          out.reason = "the ratio error " + fmt(100 * shape, "%+.2f") + " % cannot be removed: " +
                       space.free_names()[i] + " is at its " + (at_upper ? "upper" : "lower") +
                       " bound and the slope points outside; the best point is the nearest reachable";
        }
      }
    }
  }
  out.run_overrides = best ? forward.run_overrides(best->point) : std::vector<std::string>{};
  return out;
}

}  // namespace cal
