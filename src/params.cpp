#include "pamctl/params.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

namespace pamctl {

namespace {
std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

std::string number_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

std::string Range::bound_text() const {
  const std::string d = describe();
  constexpr std::string_view prefix = "a number ";
  return d.rfind(prefix, 0) == 0 ? d.substr(prefix.size()) : d;
}

std::string Range::describe() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "a finite number";
  if (hi_inf) return std::string(lo_open ? "a number > " : "a number >= ") + fmt(lo);
  if (lo_inf) return std::string(hi_open ? "a number < " : "a number <= ") + fmt(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) + (hi_open ? ")" : "]");
}

void JointBroadcast::joint_vector(const Param&, Eigen::VectorXd& v) {
  const auto n = static_cast<Eigen::Index>(n_);
  if (v.size() != n) v = Eigen::VectorXd::Constant(n, v.size() ? v[0] : 0.0);
}

void JointBroadcast::joint_matrix(const Param&, Eigen::MatrixXd& m) {
  const auto n = static_cast<Eigen::Index>(n_);
  if (m.rows() == n && m.cols() == n) return;
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(n, n, m.size() > 1 ? m(0, 1) : 0.0);
  out.diagonal().setConstant(m.size() ? m(0, 0) : 0.0);
  m = out;
}

std::string DeclaredRangeCheck::path(const Param& p) const {
  std::string key;
  for (const auto& s : sections_) key += s + ".";
  return key + std::string(p.key);
}

void DeclaredRangeCheck::fail_range(const Param& p) const {
  throw ParamError(path(p), who_ + ": " + std::string(p.key) + " must be " + p.range.bound_text());
}

void DeclaredRangeCheck::number(const Param& p, double& v) {
  if (!std::isfinite(v) || !p.range.contains(v)) fail_range(p);
}

void DeclaredRangeCheck::joint_vector(const Param& p, Eigen::VectorXd& v) {
  if (n_ > 0 && v.size() != static_cast<Eigen::Index>(n_))
    throw ParamError(path(p),
                     who_ + ": " + std::string(p.key) + " needs one entry per joint (" + std::to_string(n_) + ")");
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]) || !p.range.contains(v[i])) fail_range(p);
}

void DeclaredRangeCheck::joint_matrix(const Param& p, Eigen::MatrixXd& m) {
  if (n_ > 0 && (m.rows() != static_cast<Eigen::Index>(n_) || m.cols() != static_cast<Eigen::Index>(n_)))
    throw ParamError(path(p),
                     who_ + ": " + std::string(p.key) + " must be " + std::to_string(n_) + " x " + std::to_string(n_));
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!std::isfinite(m.data()[i]) || !p.range.contains(m.data()[i])) fail_range(p);
}

void DeclaredRangeCheck::begin_section(std::string_view key, std::string_view) { sections_.emplace_back(key); }

void DeclaredRangeCheck::end_section() {
  if (!sections_.empty()) sections_.pop_back();
}

}  // namespace pamctl
