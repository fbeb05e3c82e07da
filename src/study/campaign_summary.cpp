/// @file campaign_summary.cpp
/// A campaign's summary (campaign_summary.hpp): statistics per controller and grid point,
/// summary.md's text and table, summary.csv. Made from the rows alone, so every way of running
/// a campaign gives these bytes.

#include "pamctl/study/campaign_summary.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "pamctl/report/markdown.hpp"

namespace pamctl {

namespace {

using io::exact;

double sum_of(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return s;
}

// Numbers for people (summary.md): 3 significant digits, no "e+05".
std::string g3(double v) { return format_number(v, 3); }
std::string num(double v) { return format_number(v, 12); }

std::string grid_label(const Campaign& c, std::size_t g) {
  std::string s;
  std::vector<std::string> gv(c.grid.size());
  for (std::size_t p = c.grid.size(); p-- > 0;) {
    gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
    g /= c.grid[p].values.size();
  }
  for (std::size_t p = 0; p < c.grid.size(); ++p) s += (p ? ", " : "") + c.grid[p].path + " = " + gv[p];
  return s;
}

std::string distribution_text(const CampaignParameter& p) {
  const auto list = [&] {
    std::string s;
    for (const auto& v : p.values) s += (s.empty() ? "" : ", ") + v;
    return s;
  };
  const auto bounds = [&](double lo_default) {
    std::string s;
    if (p.lo > lo_default) s += ", min " + num(p.lo);
    if (p.hi < 1e300) s += ", max " + num(p.hi);
    return s;
  };
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      return "uniform [" + num(p.a) + ", " + num(p.b) + "]";
    case CampaignParameter::Kind::Normal:
      return "normal, mean " + num(p.a) + ", std " + num(p.b) + bounds(-1e300);
    case CampaignParameter::Kind::LogNormal:
      return "log-normal, median " + num(p.a) + ", sigma " + num(p.b) + bounds(0.0);
    case CampaignParameter::Kind::Choice:
      return "choice of " + list();
    case CampaignParameter::Kind::Grid:
      return "grid: " + list();
  }
  return "";
}

}  // namespace

double campaign_worst_joint(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

double campaign_metric(const CampaignRow& r, std::size_t m) {
  switch (m) {
    case 0:
      return campaign_worst_joint(r.rmse);
    case 1:
      return campaign_worst_joint(r.max_abs_e);
    case 2:
      return sum_of(r.total_variation);
    default:
      return sum_of(r.energy);
  }
}

std::string campaign_group_name(const Campaign& c, std::size_t grid, const std::string& controller) {
  return c.grid.empty() ? controller : controller + " @ " + grid_label(c, grid);
}

double sorted_quantile(const std::vector<double>& v, double p) {
  const double h = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<CampaignStats> campaign_stats(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::vector<CampaignStats> out;
  std::map<std::pair<std::size_t, std::string>, std::size_t> at;
  for (std::size_t g = 0; g < c.grid_points(); ++g)
    for (const auto& t : c.controllers) {
      at[{g, t}] = out.size();
      CampaignStats s;
      s.controller = t;
      s.grid = g;
      out.push_back(std::move(s));
    }
  std::vector<std::array<std::vector<double>, 4>> values(out.size());
  for (const auto& r : rows) {
    const auto it = at.find({r.grid, r.controller});
    if (it == at.end()) continue;
    CampaignStats& s = out[it->second];
    ++s.runs;
    if (r.status == "ok") ++s.ok;
    if (r.status == "safe state") ++s.safe_state;
    if (r.status == "aborted") ++s.aborted;
    if (r.status == "error") ++s.errors;
    if (r.status == "ok" && campaign_worst_joint(r.max_abs_e) <= c.tolerance) ++s.within;
    if (r.has_metrics())
      for (std::size_t m = 0; m < 4; ++m) values[it->second][m].push_back(campaign_metric(r, m));
  }
  for (std::size_t k = 0; k < out.size(); ++k)
    for (std::size_t m = 0; m < 4; ++m) {
      auto& v = values[k][m];
      std::sort(v.begin(), v.end());
      out[k].quantiles.push_back(v.empty() ? std::array<double, 4>{NAN, NAN, NAN, NAN}
                                           : std::array<double, 4>{sorted_quantile(v, 0.05), sorted_quantile(v, 0.5),
                                                                   sorted_quantile(v, 0.95), v.back()});
    }
  return out;
}

std::string campaign_summary_markdown(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream m;
  m << "# Campaign " << c.name << "\n\n";
  if (!c.description.empty()) m << c.description << "\n\n";
  std::size_t runs = 0;
  for (const auto& s : stats) runs += s.runs;
  m << "Base scenario **" << c.base_name << "**; " << c.controllers.size() << " controller"
    << (c.controllers.size() == 1 ? "" : "s") << " × " << c.samples << " sample" << (c.samples == 1 ? "" : "s");
  if (!c.grid.empty()) m << " × " << c.grid_points() << " grid points";
  m << " = " << c.run_count() << " runs (" << runs << " here); campaign seed " << c.seed << "; sensor noise seed "
    << (c.per_sample_noise_seed ? "per sample" : "from the base") << ".\n\n";
  if (!c.fixed.empty() || !c.random.empty() || !c.grid.empty()) {
    m << "| key | varied as |\n|---|---|\n";
    for (const auto& [k, v] : c.fixed) m << "| `" << k << "` | fixed: " << v << " |\n";
    for (const auto* ps : {&c.random, &c.grid})
      for (const auto& p : *ps) m << "| `" << p.path << "` | " << distribution_text(p) << " |\n";
    m << "\n";
  }
  m << "Within tolerance: completed (status ok) with max |e| ≤ " << num(c.tolerance)
    << " rad on every joint in the metrics window. "
    << (c.samples == 1 ? "One run per row"
                       : "Quantiles (p5 / p50 / p95 / max) are over the runs with metrics (ok and safe state)")
    << "; RMSE and max |e| of the worst joint, TV and energy of the command (" << c.input
    << ") summed over the joints.\n\n"
    << campaign_summary_table(c, stats);
  return m.str();
}

std::string campaign_summary_table(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream m;
  m << "| controller | runs | within tol. | safe state | aborted / refused | RMSE [rad] | max \\|e\\| [rad] | TV | "
       "energy |\n|---|---:|---:|---:|---:|---|---|---|---|\n";
  const auto share = [](std::size_t k, std::size_t n) {
    return n ? g3(100.0 * static_cast<double>(k) / static_cast<double>(n)) + " %" : std::string("—");
  };
  for (const auto& s : stats) {
    m << "| " << campaign_group_name(c, s.grid, s.controller) << " | " << s.runs << " | " << share(s.within, s.runs)
      << " | " << share(s.safe_state, s.runs) << " | " << s.aborted << " / " << s.errors << " |";
    for (const auto& q : s.quantiles)
      m << " "
        << (std::isnan(q[0]) ? std::string("—")
            : c.samples == 1 ? g3(q[3])
                             : g3(q[0]) + " / " + g3(q[1]) + " / " + g3(q[2]) + " / " + g3(q[3]))
        << " |";
    m << "\n";
  }
  return m.str();
}

std::string campaign_summary_csv(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream o;
  o << "controller,grid";
  for (const auto& p : c.grid) o << "," << p.path;
  o << ",runs,ok,safe_state,aborted,refused,within_tolerance_share,safe_state_share";
  for (const char* name : kCampaignMetricNames)
    for (const char* q : {"p5", "p50", "p95", "max"}) o << "," << name << "_" << q;
  o << "\n";
  for (const auto& s : stats) {
    o << s.controller << "," << s.grid;
    std::size_t g = s.grid;
    std::vector<std::string> gv(c.grid.size());
    for (std::size_t p = c.grid.size(); p-- > 0;) {
      gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
      g /= c.grid[p].values.size();
    }
    for (const auto& v : gv) o << ",\"" << v << "\"";
    const double n = static_cast<double>(std::max<std::size_t>(s.runs, 1));
    o << "," << s.runs << "," << s.ok << "," << s.safe_state << "," << s.aborted << "," << s.errors << ","
      << exact(static_cast<double>(s.within) / n) << "," << exact(static_cast<double>(s.safe_state) / n);
    for (const auto& q : s.quantiles)
      for (const double v : q) o << "," << (std::isnan(v) ? std::string() : exact(v));
    o << "\n";
  }
  return o.str();
}

}  // namespace pamctl
