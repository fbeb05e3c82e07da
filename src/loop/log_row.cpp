#include "pamctl/loop/log_row.hpp"

#include <cmath>
#include <stdexcept>

#include "pamctl/control/controller.hpp"
#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/model/plant.hpp"

namespace pamctl {

std::vector<std::string> standard_signal_names(std::size_t n, const std::string& input) {
  std::vector<std::string> names{"t"};
  auto add = [&](const std::string& p, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) names.push_back(p + std::to_string(i + 1));
  };
  add("q", n);
  add("dq", n);
  add("qd", n);
  add("dqd", n);
  add("ddqd", n);
  add("e", n);
  add("s", n);
  add(input, n);
  return names;
}

std::size_t standard_column(const std::string& name, std::size_t dof, const std::string& input) {
  const auto names = standard_signal_names(dof, input);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i + 1;
  throw std::out_of_range("standard_column: '" + name + "' is not a standard signal");
}

std::vector<std::string> log_signal_names(const Plant& plant, const Controller& ctrl, LogColumns x) {
  std::vector<std::string> names = standard_signal_names(plant.dof(), plant.input_name());
  const std::size_t n = plant.dof();
  if (x.meas) {
    for (std::size_t i = 0; i < n; ++i) names.push_back("meas.q" + std::to_string(i + 1));
    for (std::size_t i = 0; i < n; ++i) names.push_back("meas.dq" + std::to_string(i + 1));
  }
  if (x.cmd)
    for (std::size_t i = 0; i < plant.input_size(); ++i)
      names.push_back("cmd." + plant.input_name() + std::to_string(i + 1));
  if (x.loop) {
    names.emplace_back("loop.frozen");
    names.emplace_back("loop.safe");
  }
  if (x.fdi)
    for (auto& s : fdi::FaultDiagnoser::signal_names(n, x.fdi_pressures)) names.push_back(std::move(s));
  for (const auto& s : plant.internal_names()) names.push_back("plant." + s);
  for (const auto& s : ctrl.internal_names()) names.push_back("ctrl." + s);
  return names;
}

LogRow::LogRow(const Plant& plant, const Controller& ctrl, LogColumns columns)
    : n_(plant.dof()),
      inputs_(plant.input_size()),
      plant_internals_(plant.internal_names().size()),
      columns_(columns),
      row_(log_signal_names(plant, ctrl, columns).size()) {
  meas_begin_ = 1 + 7 * n_ + inputs_;
  meas_end_ = meas_begin_ + (columns.meas ? 2 * n_ : 0);
  fdi_ = meas_end_ + (columns.cmd ? inputs_ : 0) + (columns.loop ? 2 : 0);
  internals_ = fdi_ + (columns.fdi ? fdi::FaultDiagnoser::signal_names(n_, columns.fdi_pressures).size() : 0);
}

void LogRow::fill(double t, const Measurement& truth, const ReferenceSample& r, const Eigen::VectorXd& surface,
                  Eigen::Ref<const Eigen::VectorXd> u_applied, const Measurement& meas,
                  Eigen::Ref<const Eigen::VectorXd> u_cmd, bool frozen, bool safe) noexcept {
  std::size_t c = 0;
  row_[c++] = t;
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = truth.q[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = truth.dq[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = r.q[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = r.dq[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = r.ddq[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = truth.q[idx(i)] - r.q[idx(i)];
  for (std::size_t i = 0; i < n_; ++i) row_[c++] = surface[idx(i)];
  for (std::size_t i = 0; i < inputs_; ++i) row_[c++] = u_applied[idx(i)];
  if (columns_.meas) {
    for (std::size_t i = 0; i < n_; ++i) row_[c++] = meas.q[idx(i)];
    for (std::size_t i = 0; i < n_; ++i) row_[c++] = meas.dq[idx(i)];
  }
  if (columns_.cmd)
    for (std::size_t i = 0; i < inputs_; ++i) row_[c++] = safe ? u_applied[idx(i)] : u_cmd[idx(i)];
  if (columns_.loop) {
    row_[c++] = frozen ? 1.0 : 0.0;
    row_[c++] = safe ? 1.0 : 0.0;
  }
}

// v − v is 0 for a finite v and NaN for ±inf and NaN: summed in four lanes, no branch, so the
// compiler vectorises the two ranges (the measurement columns may hold NaN: a dropped reading).
bool LogRow::finite() const noexcept {
  const auto all_finite = [](const double* v, std::size_t n) {
    double acc[4] = {0.0, 0.0, 0.0, 0.0};  // 0 while every v − v is 0, NaN after any non-finite v
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4)
      for (std::size_t k = 0; k < 4; ++k) acc[k] += v[i + k] - v[i + k];
    for (; i < n; ++i) acc[0] += v[i] - v[i];
    return (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0;
  };
  const double* r = row_.data();
  return all_finite(r, meas_begin_) && all_finite(r + meas_end_, row_.size() - meas_end_);
}

}  // namespace pamctl
