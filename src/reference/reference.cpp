#include "pamctl/reference/reference.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"

namespace pamctl {

// ---------------------------------------------------------------------------------------------
// Prefilter: ÿ + a1 ẏ + a0 y = K u, u constant per segment. With z = y − K u / a0 the
// homogeneous solution is propagated in closed form for distinct, repeated or complex roots.

PrefilterResponse::PrefilterResponse(const PrefilterConfig& f, std::vector<double> switch_times,
                                     std::vector<double> inputs, double y0)
    : f_(f), t_(std::move(switch_times)), u_(std::move(inputs)) {
  if (t_.empty() || t_.size() != u_.size())
    throw std::invalid_argument("PrefilterResponse: need one input per switch time");
  if (!(f_.a0 > 0.0) || !(f_.a1 > 0.0))
    throw std::invalid_argument("PrefilterResponse: a0 and a1 must be > 0 (stable filter)");
  y_start_.resize(t_.size());
  dy_start_.resize(t_.size());
  double y = y0, dy = 0.0;
  for (std::size_t i = 0; i < t_.size(); ++i) {
    y_start_[i] = y;
    dy_start_[i] = dy;
    if (i + 1 < t_.size()) {
      const double yss = f_.gain * u_[i] / f_.a0;
      double z = 0, v = 0;
      propagate(y - yss, dy, t_[i + 1] - t_[i], z, v);
      y = z + yss;
      dy = v;
    }
  }
}

void PrefilterResponse::propagate(double z0, double v0, double tau, double& z, double& v) const noexcept {
  const double a1 = f_.a1, a0 = f_.a0;
  const double disc = a1 * a1 - 4.0 * a0;
  const double tol = 1e-12 * a1 * a1;
  if (std::abs(disc) <= tol) {  // repeated root r = −a1/2
    const double r = -0.5 * a1;
    const double c = v0 - r * z0;
    const double e = std::exp(r * tau);
    z = (z0 + c * tau) * e;
    v = (c + r * (z0 + c * tau)) * e;
  } else if (disc > 0.0) {  // distinct real roots
    const double sq = std::sqrt(disc);
    const double r1 = 0.5 * (-a1 + sq), r2 = 0.5 * (-a1 - sq);
    const double c1 = (v0 - r2 * z0) / (r1 - r2);
    const double c2 = z0 - c1;
    const double e1 = std::exp(r1 * tau), e2 = std::exp(r2 * tau);
    z = c1 * e1 + c2 * e2;
    v = r1 * c1 * e1 + r2 * c2 * e2;
  } else {  // complex pair α ± iβ
    const double al = -0.5 * a1, be = 0.5 * std::sqrt(-disc);
    const double c = (v0 - al * z0) / be;
    const double e = std::exp(al * tau), cs = std::cos(be * tau), sn = std::sin(be * tau);
    z = e * (z0 * cs + c * sn);
    v = e * (al * (z0 * cs + c * sn) + be * (-z0 * sn + c * cs));
  }
}

void PrefilterResponse::eval(double t, double& y, double& dy, double& ddy) const noexcept {
  // Segment containing t (t_ is short; upper_bound is fine).
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  const double tau = std::max(0.0, t - t_[i]);
  const double u = u_[i];
  const double yss = f_.gain * u / f_.a0;
  double z = 0, v = 0;
  propagate(y_start_[i] - yss, dy_start_[i], tau, z, v);
  y = z + yss;
  dy = v;
  ddy = f_.gain * u - f_.a1 * dy - f_.a0 * y;
}

// ---------------------------------------------------------------------------------------------

StepSequenceReference::StepSequenceReference(const StepSequenceConfig& c) {
  if (c.levels.empty()) throw std::invalid_argument("step sequence: no joints");
  if (!(c.hold > 0.0)) throw std::invalid_argument("step sequence: hold must be > 0");
  joints_.reserve(c.levels.size());
  for (std::size_t j = 0; j < c.levels.size(); ++j) {
    const auto& lv = c.levels[j];
    if (lv.empty()) throw std::invalid_argument("step sequence: joint without levels");
    std::vector<double> times(lv.size());
    for (std::size_t i = 0; i < lv.size(); ++i) times[i] = c.hold * static_cast<double>(i);
    const double y0 = j < c.initial.size() ? c.initial[j] : 0.0;
    joints_.emplace_back(c.prefilter, std::move(times), lv, y0);
  }
}

void StepSequenceReference::sample(double t, ReferenceSample& out) const noexcept {
  for (std::size_t j = 0; j < joints_.size(); ++j) joints_[j].eval(t, out.q[idx(j)], out.dq[idx(j)], out.ddq[idx(j)]);
}

// ---------------------------------------------------------------------------------------------

SinusoidReference::SinusoidReference(const SinusoidConfig& c) : c_(c) {
  const auto n = c_.offset.size();
  if (n == 0 || c_.amplitude.size() != n || c_.frequency.size() != n || c_.phase.size() != n)
    throw std::invalid_argument("sinusoid: offset, amplitude, frequency, phase need one entry per joint");
}

void SinusoidReference::sample(double t, ReferenceSample& out) const noexcept {
  for (std::size_t j = 0; j < c_.offset.size(); ++j) {
    const double w = 2.0 * std::numbers::pi * c_.frequency[j];
    const double ph = w * t + c_.phase[j];
    out.q[idx(j)] = c_.offset[j] + c_.amplitude[j] * std::sin(ph);
    out.dq[idx(j)] = c_.amplitude[j] * w * std::cos(ph);
    out.ddq[idx(j)] = -c_.amplitude[j] * w * w * std::sin(ph);
  }
}

// ---------------------------------------------------------------------------------------------

EllipseReference::EllipseReference(const EllipseConfig& c) : c_(c) {
  if (!(c_.link_length > 0.0) || !(c_.period > 0.0))
    throw std::invalid_argument("ellipse: link_length and period must be > 0");
  // Every point of the ellipse must be reachable and away from the stretched singularity.
  for (int k = 0; k < 360; ++k) {
    const double th = 2.0 * std::numbers::pi * k / 360.0;
    const double r = std::hypot(c_.cx + c_.ax * std::cos(th), c_.cy + c_.ay * std::sin(th));
    if (r >= 2.0 * c_.link_length * (1.0 - 1e-6) || r <= 1e-9)
      throw std::invalid_argument("ellipse: path leaves the arm's reachable annulus (0, 2 l)");
  }
}

void EllipseReference::task(double t, double* x6) const noexcept {
  const double w = 2.0 * std::numbers::pi / c_.period;
  const double c = std::cos(w * t), s = std::sin(w * t);
  x6[0] = c_.cx + c_.ax * c;
  x6[1] = c_.cy + c_.ay * s;
  x6[2] = -c_.ax * w * s;
  x6[3] = c_.ay * w * c;
  x6[4] = -c_.ax * w * w * c;
  x6[5] = -c_.ay * w * w * s;
}

bool EllipseReference::inverse_kinematics(double x, double y, double& q1, double& q2) const noexcept {
  const double l = c_.link_length;
  const double c2 = (x * x + y * y - 2.0 * l * l) / (2.0 * l * l);
  if (c2 < -1.0 || c2 > 1.0) return false;
  const double s2 = (c_.elbow_up ? -1.0 : 1.0) * std::sqrt(std::max(0.0, 1.0 - c2 * c2));
  q2 = std::atan2(s2, c2);
  q1 = std::atan2(y, x) - std::atan2(l * s2, l + l * c2);
  return true;
}

void EllipseReference::forward_kinematics(double q1, double q2, double& x, double& y) const noexcept {
  const double l = c_.link_length;
  x = l * std::cos(q1) + l * std::cos(q1 + q2);
  y = l * std::sin(q1) + l * std::sin(q1 + q2);
}

void EllipseReference::sample(double t, ReferenceSample& out) const noexcept {
  double p[6];
  task(t, p);
  double q1 = 0, q2 = 0;
  (void)inverse_kinematics(p[0], p[1], q1, q2);  // reachability checked at construction
  const double l = c_.link_length;
  const double s1 = std::sin(q1), c1 = std::cos(q1);
  const double s12 = std::sin(q1 + q2), c12 = std::cos(q1 + q2);
  Eigen::Matrix2d J;
  J << -l * s1 - l * s12, -l * s12, l * c1 + l * c12, l * c12;
  const Eigen::Vector2d dq = J.inverse() * Eigen::Vector2d(p[2], p[3]);
  const double w1 = dq[0], w12 = dq[0] + dq[1];
  // J̇ q̇ = −l [c1 w1² + c12 w12², s1 w1² + s12 w12²]
  const Eigen::Vector2d Jdot_dq(-l * (c1 * w1 * w1 + c12 * w12 * w12), -l * (s1 * w1 * w1 + s12 * w12 * w12));
  const Eigen::Vector2d ddq = J.inverse() * (Eigen::Vector2d(p[4], p[5]) - Jdot_dq);
  out.q[0] = q1;
  out.q[1] = q2;
  out.dq[0] = dq[0];
  out.dq[1] = dq[1];
  out.ddq[0] = ddq[0];
  out.ddq[1] = ddq[1];
}

// ---------------------------------------------------------------------------------------------

namespace {
[[noreturn]] void csv_fail(const std::filesystem::path& f, std::size_t line, const std::string& what) {
  throw InputError(f.string() + ":" + std::to_string(line) + ": " + what);
}

// Natural cubic spline second derivatives (tridiagonal solve).
std::vector<double> spline_m(const std::vector<double>& t, const std::vector<double>& y) {
  const std::size_t n = t.size();
  std::vector<double> m(n, 0.0);
  if (n < 3) return m;
  std::vector<double> c(n, 0.0), d(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    const double a = h0, b = 2.0 * (h0 + h1), cc = h1;
    const double r = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
    const double denom = b - a * c[i - 1];
    c[i] = cc / denom;
    d[i] = (r - a * d[i - 1]) / denom;
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    m[i] = d[i] - c[i] * m[i + 1];
    if (i == 1) break;
  }
  return m;
}
}  // namespace

namespace {

/// The cells of one comma-separated line.
std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  return cells;
}

/// The first non-comment line: the header's column count (t, q [, dq [, ddq]]), or an error.
std::size_t header_columns(const std::filesystem::path& file, std::size_t lineno, const std::vector<std::string>& cells,
                           std::size_t n) {
  // A header line starts with a non-numeric first cell ("t", "time").
  char* end = nullptr;
  const std::string first = cells.empty() ? "" : cells[0];
  std::strtod(first.c_str(), &end);
  if (end != first.c_str()) csv_fail(file, lineno, "missing header line (e.g. 't,q1,q2')");
  const std::size_t ncols = cells.size();
  if (ncols != 1 + n && ncols != 1 + 2 * n && ncols != 1 + 3 * n)
    csv_fail(file, lineno,
             "header has " + std::to_string(ncols) + " columns; expected " + std::to_string(1 + n) + " (t, q), " +
                 std::to_string(1 + 2 * n) + " (t, q, dq) or " + std::to_string(1 + 3 * n) + " (t, q, dq, ddq)");
  return ncols;
}

/// A data row's cells as finite numbers, or an error naming the line and the column.
std::vector<double> row_values(const std::filesystem::path& file, std::size_t lineno,
                               const std::vector<std::string>& cells, std::size_t ncols) {
  if (cells.size() != ncols)
    csv_fail(file, lineno, "has " + std::to_string(cells.size()) + " cells, header has " + std::to_string(ncols));
  std::vector<double> v(ncols);
  for (std::size_t k = 0; k < ncols; ++k) {
    const std::string& s = cells[k];
    if (s.find('\0') != std::string::npos)
      csv_fail(file, lineno, "column " + std::to_string(k + 1) + ": contains a NUL byte (not a text file?)");
    char* end = nullptr;
    v[k] = std::strtod(s.c_str(), &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (s.empty() || end == s.c_str() || (end && *end != '\0'))
      csv_fail(file, lineno, "column " + std::to_string(k + 1) + ": '" + s + "' is not a number");
    if (!std::isfinite(v[k]))
      csv_fail(file, lineno, "column " + std::to_string(k + 1) + ": value must be finite (got '" + s + "')");
  }
  return v;
}

}  // namespace

CsvReference::CsvReference(const std::filesystem::path& file, std::size_t dof, const CsvLimits& limits) : n_(dof) {
  check_input_file(file, "reference CSV file", limits.max_bytes);  // a FIFO, /dev/zero, a directory: refused
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open reference CSV file");
  if (dof == 0) throw InputError(file.string() + ": reference needs at least one joint");
  std::string line;
  std::size_t lineno = 0;
  std::size_t ncols = 0;
  q_.assign(n_, {});
  dq_.assign(n_, {});
  ddq_.assign(n_, {});
  bool header_seen = false;
  std::vector<std::size_t> row_line;  // file line of every data row
  for (;;) {
    const LineRead got = read_line(in, line, limits.max_line);
    if (got == LineRead::End) break;
    ++lineno;
    if (got == LineRead::TooLong)
      csv_fail(
          file, lineno,
          "line longer than " + std::to_string(limits.max_line) + " characters (the limit of a reference CSV line)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = split_cells(line);
    if (!header_seen) {
      header_seen = true;
      ncols = header_columns(file, lineno, cells, n_);
      continue;
    }
    const std::vector<double> v = row_values(file, lineno, cells, ncols);
    if (!t_.empty() && !(v[0] > t_.back()))
      csv_fail(file, lineno,
               "time " + cells[0] + " is not greater than the previous row's; time must increase strictly");
    if (t_.empty() && v[0] < 0.0) csv_fail(file, lineno, "time must be >= 0");
    if (t_.size() == limits.max_rows)
      csv_fail(file, lineno,
               "more than " + std::to_string(limits.max_rows) + " data rows (the limit of a reference CSV file)");
    t_.push_back(v[0]);
    row_line.push_back(lineno);
    for (std::size_t j = 0; j < n_; ++j) {
      q_[j].push_back(v[1 + j]);
      if (ncols >= 1 + 2 * n_) dq_[j].push_back(v[1 + n_ + j]);
      if (ncols == 1 + 3 * n_) ddq_[j].push_back(v[1 + 2 * n_ + j]);
    }
  }
  if (t_.size() < 2) throw InputError(file.string() + ": reference needs at least two data rows");
  has_dq_ = ncols >= 1 + 2 * n_;
  has_ddq_ = ncols == 1 + 3 * n_;
  if (!has_dq_) {
    m_.resize(n_);
    for (std::size_t j = 0; j < n_; ++j) m_[j] = spline_m(t_, q_[j]);
  }
  check_between_rows(file, row_line);
}

void CsvReference::check_between_rows(const std::filesystem::path& file,
                                      const std::vector<std::size_t>& row_line) const {
  // q_d, q̇_d and q̈_d must stay finite between the rows, not only at them (fuzz/fuzz_csv: q = -1e308
  // 0.1 s after q = 0 gave q̇_d = -inf): bound every term sample() adds up, per segment.
  constexpr double kLimit = 1e300;
  for (std::size_t i = 0; i + 1 < t_.size(); ++i) {
    const double h = t_[i + 1] - t_[i];
    for (std::size_t j = 0; j < n_; ++j) {
      const double y0 = q_[j][i], y1 = q_[j][i + 1];
      double qb = std::abs(y0) + std::abs(y1), dqb = 0, ddqb = 0;
      if (has_dq_) {
        dqb = std::abs(dq_[j][i]) + std::abs(dq_[j][i + 1]);
        ddqb = has_ddq_ ? std::abs(ddq_[j][i]) + std::abs(ddq_[j][i + 1]) : std::abs(dq_[j][i + 1] - dq_[j][i]) / h;
      } else {
        const double mm = std::abs(m_[j][i]) + std::abs(m_[j][i + 1]);
        qb += mm * h * h / 6.0;
        dqb = std::abs(y1 - y0) / h + mm * h / 3.0;
        ddqb = mm;
      }
      if (!(qb < kLimit && dqb < kLimit && ddqb < kLimit))
        csv_fail(file, row_line[i + 1],
                 "joint " + std::to_string(j + 1) +
                     ": the interpolated reference or its derivatives overflow between this row and the previous "
                     "one (values too large for the time step)");
    }
  }
}

void CsvReference::sample(double t, ReferenceSample& out) const noexcept {
  const std::size_t n = t_.size();
  if (t <= t_.front() || t >= t_.back()) {
    const std::size_t r = t <= t_.front() ? 0 : n - 1;
    for (std::size_t j = 0; j < n_; ++j) {
      out.q[idx(j)] = q_[j][r];
      out.dq[idx(j)] = 0.0;
      out.ddq[idx(j)] = 0.0;
    }
    return;
  }
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - t_.begin()) - 1;
  const double h = t_[i + 1] - t_[i];
  const double a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto& y = q_[j];
    if (has_dq_) {
      out.q[idx(j)] = a * y[i] + b * y[i + 1];
      out.dq[idx(j)] = a * dq_[j][i] + b * dq_[j][i + 1];
      out.ddq[idx(j)] = has_ddq_ ? a * ddq_[j][i] + b * ddq_[j][i + 1] : (dq_[j][i + 1] - dq_[j][i]) / h;
    } else {
      const auto& m = m_[j];
      out.q[idx(j)] = a * y[i] + b * y[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0;
      out.dq[idx(j)] = (y[i + 1] - y[i]) / h + (-(3 * a * a - 1) * m[i] + (3 * b * b - 1) * m[i + 1]) * h / 6.0;
      out.ddq[idx(j)] = a * m[i] + b * m[i + 1];
    }
  }
}

}  // namespace pamctl
