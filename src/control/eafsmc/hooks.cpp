/// @file hooks.cpp
/// EAFSMC's answers to the study hooks (control/introspection.hpp): the rule count
/// by fuzzy system, the final consequents, the repeat for the a-posteriori Lyapunov monitor of
/// eq 38, and what Figure 8 and the adapted-surface figures draw.

#include <algorithm>
#include <cstdio>

#include "pamctl/control/eafsmc.hpp"

namespace pamctl {

std::string Eafsmc::rule_breakdown() const {
  char b[160];
  std::snprintf(b, sizeof b, "(m+1) x %zu (grid over s: F^_j, b^_j1..b^_jm) + %zu (single-input h^_j)", grid_rules(),
                single_rules());
  return b;
}

StateSummary Eafsmc::adapted_state_summary() const {
  return {"final consequents",
          {{"max |theta_grid|", st_.grid.cwiseAbs().maxCoeff()}, {"max |theta_h|", st_.theta_h.cwiseAbs().maxCoeff()}}};
}

LyapunovRerun Eafsmc::lyapunov_rerun() const {
  if (!c_.log_lyapunov) return {};
  auto again = std::make_unique<Eafsmc>(c_);
  again->set_lyapunov_reference(st_);  // θ* = the final θ of this run
  // With a dead zone, eq 40's V̇ ≤ 0 holds outside the zone only: the monitor's band widens to it.
  const double zone = robust_.width().size() > 0 ? robust_.width().maxCoeff() : 0.0;
  return {std::move(again), std::max(c_.lyapunov_s_bound, zone)};
}

bool Eafsmc::ended_at_lyapunov_reference() const noexcept {
  return (st_.grid - ref_.grid).cwiseAbs().maxCoeff() == 0.0;
}

std::vector<MembershipFigure> Eafsmc::membership_figures() const {
  return {{"membership_grid", "membership functions of s_j (grid systems F, B; eq 46)", &c_.mf_grid},
          {"membership_single", "membership functions of s_j (single-input H_j)", &c_.mf_single}};
}

std::vector<fuzzy::FuzzySystem> Eafsmc::fuzzy_systems() const {
  const Eigen::Index m = lambda_.size();
  std::vector<fuzzy::FuzzySystem> out;
  fuzzy::FuzzySystem grid;
  for (Eigen::Index i = 0; i < m; ++i) {
    grid.inputs.push_back("s" + std::to_string(i + 1));
    grid.partitions.push_back(&grid_.partition(static_cast<std::size_t>(i)));
    grid.gains.push_back(c_.premise_gain[i]);
  }
  const auto column = [&](Eigen::Index c) {  // Θ is row-major: a column is strided
    std::vector<double> v(static_cast<std::size_t>(st_.grid.rows()));
    for (Eigen::Index l = 0; l < st_.grid.rows(); ++l) v[static_cast<std::size_t>(l)] = st_.grid(l, c);
    return v;
  };
  for (Eigen::Index j = 0; j < m; ++j) {
    fuzzy::FuzzySystem f = grid;
    f.name = "F_" + std::to_string(j + 1);
    f.consequents = column(j);
    out.push_back(std::move(f));
  }
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index k = 0; k < m; ++k) {
      fuzzy::FuzzySystem b = grid;
      b.name = "B_" + std::to_string(j + 1) + std::to_string(k + 1);
      b.consequents = column(m + j * m + k);
      out.push_back(std::move(b));
    }
  for (Eigen::Index j = 0; j < m; ++j) {
    fuzzy::FuzzySystem h;
    h.name = "H_" + std::to_string(j + 1);
    h.inputs = {"s" + std::to_string(j + 1)};
    h.partitions = {&single_.partition(0)};
    h.gains = {c_.premise_gain[j]};
    h.consequents.assign(st_.theta_h.col(j).data(), st_.theta_h.col(j).data() + st_.theta_h.rows());
    out.push_back(std::move(h));
  }
  return out;
}

std::vector<std::string> Eafsmc::adapted_surface_names() const {
  if (dof() != 2) return {};
  return {"F1", "F2", "B11", "B12", "B21", "B22"};
}

void Eafsmc::adapted_surface(const Eigen::VectorXd& s, double* out) const {
  Eigen::VectorXd F, H;
  Eigen::MatrixXd B;
  evaluate(s, F, B, H);
  const Eigen::Index m = lambda_.size();
  for (Eigen::Index j = 0; j < m; ++j) *out++ = F[j];
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index k = 0; k < m; ++k) *out++ = B(j, k);
}

}  // namespace pamctl
