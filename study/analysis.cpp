#include "study/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace study {
namespace {

double r_squared(const std::vector<double>& x, const std::vector<double>& y, double slope,
                 double intercept) {
  double mean = 0;
  for (double v : y) mean += v / static_cast<double>(y.size());
  double ss_res = 0, ss_tot = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = y[i] - (slope * x[i] + intercept);
    ss_res += e * e;
    ss_tot += (y[i] - mean) * (y[i] - mean);
  }
  if (ss_tot == 0) return ss_res == 0 ? 1.0 : kUnset;
  return 1.0 - ss_res / ss_tot;
}

bool diagonal(const SweepRow& r) {
  return std::fabs(r.sigma_n - r.sigma_s) <=
         1e-9 * std::max(std::fabs(r.sigma_n), std::fabs(r.sigma_s));
}

// A ratio as a group key: 9 significant digits, so 0.5 / 0.25 and 1.0 / 0.5 meet.
double key9(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return std::strtod(buf, nullptr);
}

RatioStats stats(double mu, const std::vector<double>& v) {
  RatioStats s;
  s.mu_b = mu;
  s.n = v.size();
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  s.mean = 0;
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return kUnset;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LinearFit f;
  f.n = std::min(x.size(), y.size());
  if (f.n < 2) return f;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    mx += x[i] / static_cast<double>(f.n);
    my += y[i] / static_cast<double>(f.n);
  }
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0)) return f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r2 = r_squared(x, y, f.slope, f.intercept);
  return f;
}

LinearFit fit_proportional(const std::vector<double>& x, const std::vector<double>& y) {
  LinearFit f;
  f.n = std::min(x.size(), y.size());
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  if (!(sxx > 0)) return f;
  f.slope = sxy / sxx;
  f.intercept = 0;
  f.r2 = f.n >= 2 ? r_squared(x, y, f.slope, 0) : kUnset;
  return f;
}

std::vector<SweepRow> sweep_rows(const io::TableFile& t) {
  if (t.spec().kind != "sweep")
    throw std::runtime_error(t.path() + " is a '" + t.spec().kind +
                             "' table, not a sweep table (icedem sweep writes those)");
  std::vector<std::string> others;
  if (const auto a = t.spec().attributes.find("axes"); a != t.spec().attributes.end()) {
    std::istringstream in(a->second);
    for (std::string key; std::getline(in, key);)
      if (!key.empty() && key != "material.sigma_n_MPa" && key != "material.sigma_s_MPa" &&
          key != "material.mu_b")
        others.push_back(key);
  }
  const auto point = t.column_doubles("point");
  const auto scene = t.column_strings("scene");
  const auto sn = t.column_doubles("sigma_n_b_MPa");
  const auto ss = t.column_doubles("sigma_s_b_MPa");
  const auto mu = t.column_doubles("mu_b");
  const auto sigma = t.column_doubles("sigma_MPa");
  const auto status = t.column_strings("status");
  // Tables written before the column existed have no contact_lost_step: nothing is flagged.
  std::vector<double> lost;
  const auto& cols = t.columns();
  if (std::any_of(cols.begin(), cols.end(),
                  [](const io::Column& c) { return c.name == "contact_lost_step"; }))
    lost = t.column_doubles("contact_lost_step");
  std::vector<std::size_t> other_cols;
  for (const std::string& k : others) other_cols.push_back(t.column_index(k));
  std::vector<SweepRow> rows(t.rows());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SweepRow& r = rows[i];
    r.point = static_cast<std::int64_t>(point[i]);
    r.scene = scene[i];
    r.sigma_n = sn[i];
    r.sigma_s = ss[i];
    r.mu_b = mu[i];
    r.sigma = sigma[i];
    r.status = status[i];
    r.contact_lost = !lost.empty() && lost[i] >= 0;
    for (std::size_t c = 0; c < other_cols.size(); ++c) {
      const io::Cell& cell = t.row(i)[other_cols[c]];
      std::string v = std::visit(
          [](const auto& x) -> std::string {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, std::string>) {
              return x;
            } else {
              std::ostringstream os;
              os.precision(17);
              os << x;
              return os.str();
            }
          },
          cell);
      r.others += (c ? ", " : "") + others[c] + " = " + v;
    }
  }
  return rows;
}

const RatioStats* at_mu(const std::vector<RatioStats>& v, double mu) {
  for (const RatioStats& s : v)
    if (std::fabs(s.mu_b - mu) <= 1e-9) return &s;
  return nullptr;
}

namespace {

// The runs that enter, by parameter point: the first "ok" row of each (point, scene).
using ByPoint = std::map<std::int64_t, const SweepRow*>;
struct Runs {
  ByPoint comp, bend;
};

Runs count_runs(const std::vector<SweepRow>& rows, Analysis& a) {
  Runs out;
  a.runs = rows.size();
  for (const SweepRow& r : rows) {
    if (r.status != "ok" || !std::isfinite(r.sigma)) {
      ++a.failed;
      continue;
    }
    ++a.ok;
    if (r.contact_lost) {
      ++a.contact_lost;
      continue;
    }
    auto& m = r.scene == "compression" ? out.comp : out.bend;
    m.emplace(r.point, &r);
  }
  return out;
}

// sigma_c / sigma_f at every point with both tests, by mu_b, and Eq. 12 on the diagonal.
void fit_ratios(const Runs& runs, Analysis& a) {
  std::map<double, std::vector<double>> grid, diag;  // by mu_b
  std::vector<double> mu12, ratio12;
  for (const auto& [point, c] : runs.comp) {
    const auto b = runs.bend.find(point);
    if (b == runs.bend.end() || !(b->second->sigma > 0)) continue;
    ++a.pairs;
    const double ratio = c->sigma / b->second->sigma;
    grid[c->mu_b].push_back(ratio);
    if (diagonal(*c)) {
      diag[c->mu_b].push_back(ratio);
      mu12.push_back(c->mu_b);
      ratio12.push_back(ratio);
    }
  }
  for (const auto& [mu, v] : grid) a.ratio_grid.push_back(stats(mu, v));
  for (const auto& [mu, v] : diag) a.ratio_diagonal.push_back(stats(mu, v));
  a.eq12 = fit_line(mu12, ratio12);
}

// Eqs. 13 and 14 on the diagonal sigma_b = sigma_n^b = sigma_s^b.
void fit_strengths(const Runs& runs, Analysis& a) {
  std::map<double, std::pair<std::vector<double>, std::vector<double>>> c_by_mu, f_by_mu;
  std::vector<double> all_b, all_f;
  for (const auto& [point, r] : runs.comp)
    if (diagonal(*r)) {
      c_by_mu[r->mu_b].first.push_back(r->sigma_n);
      c_by_mu[r->mu_b].second.push_back(r->sigma);
    }
  for (const auto& [point, r] : runs.bend)
    if (diagonal(*r)) {
      f_by_mu[r->mu_b].first.push_back(r->sigma_n);
      f_by_mu[r->mu_b].second.push_back(r->sigma);
      all_b.push_back(r->sigma_n);
      all_f.push_back(r->sigma);
    }
  std::vector<double> mu13, k13;
  for (const auto& [mu, xy] : c_by_mu) {
    a.eq13_per_mu.push_back({mu, fit_proportional(xy.first, xy.second)});
    if (std::isfinite(a.eq13_per_mu.back().fit.slope)) {
      mu13.push_back(mu);
      k13.push_back(a.eq13_per_mu.back().fit.slope);
    }
  }
  a.eq13 = fit_line(mu13, k13);
  for (const auto& [mu, xy] : f_by_mu)
    a.eq14_per_mu.push_back({mu, fit_proportional(xy.first, xy.second)});
  a.eq14 = fit_proportional(all_b, all_f);
}

// docs/model.md 9: sigma / sigma_n^b is a function of (alpha, mu_b) alone. The groups of runs
// that differ only in sigma_n^b (at least two strengths), by scene, with their spread.
std::map<std::string, std::vector<ScalingGroup>> scaling_groups(const Runs& runs) {
  using Key = std::tuple<std::string, double, double, std::string>;
  std::map<Key, std::vector<std::pair<double, double>>> groups;
  for (const auto* m : {&runs.comp, &runs.bend})
    for (const auto& [point, r] : *m)
      if (r->sigma_n > 0)
        groups[{r->scene, key9(r->sigma_s / r->sigma_n), r->mu_b, r->others}].emplace_back(
            r->sigma_n, r->sigma / r->sigma_n);
  std::map<std::string, std::vector<ScalingGroup>> by_scene;
  for (auto& [key, v] : groups) {
    std::sort(v.begin(), v.end());
    if (v.size() < 2 || v.front().first == v.back().first) continue;
    ScalingGroup g;
    std::tie(g.scene, g.alpha, g.mu_b, g.others) = key;
    double lo = v.front().second, hi = lo, mean = 0;
    for (const auto& [s, y] : v) {
      g.sigma_n.push_back(s);
      g.normalised.push_back(y);
      lo = std::min(lo, y);
      hi = std::max(hi, y);
      mean += y / static_cast<double>(v.size());
    }
    g.spread = (hi - lo) / mean;
    by_scene[g.scene].push_back(std::move(g));
  }
  return by_scene;
}

// The worst and the median spread of each scene's groups.
void check_scaling(const std::map<std::string, std::vector<ScalingGroup>>& by_scene, Analysis& a) {
  for (const char* scene : {"compression", "bending"}) {
    const auto it = by_scene.find(scene);
    if (it == by_scene.end()) continue;
    ScalingCheck c;
    c.scene = scene;
    c.groups = it->second.size();
    std::vector<double> spreads;
    for (const ScalingGroup& g : it->second) {
      spreads.push_back(g.spread);
      if (!(g.spread <= c.max_spread)) {
        c.max_spread = g.spread;
        c.worst = g;
      }
    }
    c.median_spread = median(spreads);
    a.scaling.push_back(std::move(c));
  }
}

}  // namespace

Analysis analyze(const std::vector<SweepRow>& rows) {
  Analysis a;
  const Runs runs = count_runs(rows, a);
  fit_ratios(runs, a);
  fit_strengths(runs, a);
  check_scaling(scaling_groups(runs), a);
  return a;
}

}  // namespace study
