#pragma once
/// @file log_row.hpp
/// One logged sample of the loop, laid out once for the CSV header and the rows:
///
///   t, q*, dq*, qd*, dqd*, ddqd*, e*, s*, <input>*          the truth, the reference, the command delivered
///   [meas.q*, meas.dq*]                                    what the controller saw (LogColumns::meas)
///   [cmd.<input>*]                                         what it asked for (LogColumns::cmd)
///   [loop.frozen, loop.safe]                               (LogColumns::loop)
///   [fdi.*]                                                the fault diagnosis (LogColumns::fdi)
///   plant.<internal>*, ctrl.<internal>*
///
/// The simulator and a hardware loop fill it the same way, so their logs read alike.

#include <span>
#include <string>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

class Plant;
class Controller;

/// Which optional column groups a log has.
struct LogColumns {
  bool meas = false, cmd = false, loop = false;
  bool fdi = false, fdi_pressures = false;  ///< fdi.* (fdi::FaultDiagnoser::signal_names), with the chamber residuals
};

/// The plant/reference part of the header (t, q, dq, qd, dqd, ddqd, e, s, <input>), which is
/// the same for every controller; controller internals follow it.
std::vector<std::string> standard_signal_names(std::size_t dof, const std::string& input = "tau");

/// 1-based column of a standard signal in every log of a dof-joint plant (for gnuplot's fast
/// numeric column access). Throws std::out_of_range for names outside the standard part.
std::size_t standard_column(const std::string& name, std::size_t dof, const std::string& input = "tau");

/// The header: standard_signal_names(), the optional groups, plant.* and ctrl.* internals.
std::vector<std::string> log_signal_names(const Plant& plant, const Controller& ctrl, LogColumns columns);

class LogRow {
 public:
  LogRow(const Plant& plant, const Controller& ctrl, LogColumns columns);

  /// Writes sample t up to the internals: truth (the standard columns measure the arm), the
  /// reference, e = q − q_d, the controller's surface, the delivered input u_applied, the
  /// measurement, the command (u_applied in the safe state, where the controller is not
  /// called) and the loop flags. No allocation.
  void fill(double t, const Measurement& truth, const ReferenceSample& r, const Eigen::VectorXd& surface,
            Eigen::Ref<const Eigen::VectorXd> u_applied, const Measurement& meas,
            Eigen::Ref<const Eigen::VectorXd> u_cmd, bool frozen, bool safe) noexcept;
  /// Where the fault diagnosis writes its columns (fdi::FaultDiagnoser::write).
  [[nodiscard]] double* fdi_columns() noexcept { return row_.data() + fdi_; }
  /// Where Plant::internals and Controller::internals write.
  [[nodiscard]] double* plant_internals() noexcept { return row_.data() + internals_; }
  [[nodiscard]] double* controller_internals() noexcept { return row_.data() + internals_ + plant_internals_; }
  /// Every column finite, except meas.* (a missing reading is a valid record).
  [[nodiscard]] bool finite() const noexcept;
  [[nodiscard]] std::span<const double> values() const noexcept { return row_; }

 private:
  std::size_t n_, inputs_, plant_internals_, fdi_ = 0, internals_ = 0;
  LogColumns columns_;
  std::size_t meas_begin_ = 0, meas_end_ = 0;
  std::vector<double> row_;
};

}  // namespace pamctl
