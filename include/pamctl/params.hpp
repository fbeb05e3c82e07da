#pragma once
/// @file params.hpp
/// Declared parameters: a configuration struct lists each of its parameters once — key,
/// unit, allowed range, per-joint or scalar, help — in a `visit(ParamVisitor&, Config&)`
/// function, and every consumer is a visitor over that one declaration (the way Drake's
/// `Serialize(Archive*)` drives every archive):
///
///   * the scenario reader (src/io/controller_section.cpp) reads, range-checks and records
///     each value into the effective config.yaml, in declaration order;
///   * JointBroadcast sizes per-joint values for an n-joint plant (joint 1's value repeated);
///   * ParamTable lists every parameter for `pamctl controllers TYPE`.
///
/// A visit function may branch on values it has visited (a preset key replaces the defaults,
/// a mode enables more keys) and report cross-key problems with fail(key, ...).

#include <Eigen/Core>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pamctl {

namespace fuzzy {
class InputPartition;
}

/// An interval of allowed numbers.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< lo itself excluded
  bool hi_open = false;
  [[nodiscard]] bool contains(double v) const noexcept {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  [[nodiscard]] std::string describe() const;  ///< "a number > 0", "a number in [0, 1]"
  /// The bound alone: "> 0", ">= 0", "in [0, 1]", "a finite number" (what a value "must be").
  [[nodiscard]] std::string bound_text() const;
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range any() { return {}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
};

/// The shortest text that reads back as the same double ("0.05", "1", "1e-09").
[[nodiscard]] std::string number_text(double v);

/// One parameter's declaration.
struct Param {
  std::string_view key;   ///< the YAML key
  std::string_view unit;  ///< SI unit ("1/s", "N m"; "" for dimensionless or not a number)
  std::string_view help;  ///< one line: what it is, with the paper equation where there is one
  Range range = Range::any();
};

/// A constructor's complaint about one parameter: `key` is its path inside the controller's
/// section ("projection.sigma_max"), so the reader can name the real key.
class ParamError : public std::invalid_argument {
 public:
  ParamError(std::string key, const std::string& what) : std::invalid_argument(what), key_(std::move(key)) {}
  [[nodiscard]] const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

class ParamVisitor {
 public:
  virtual ~ParamVisitor() = default;
  virtual void number(const Param& p, double& v) = 0;
  virtual void integer(const Param& p, int& v, int lo, int hi) = 0;
  virtual void boolean(const Param& p, bool& v) = 0;
  virtual void choice(const Param& p, std::string& v, const std::vector<std::string>& allowed) = 0;
  /// One value per joint.
  virtual void joint_vector(const Param& p, Eigen::VectorXd& v) = 0;
  /// An n × n matrix over the joints (broadcast: joint 1's diagonal and off-diagonal entries).
  virtual void joint_matrix(const Param& p, Eigen::MatrixXd& m) = 0;
  /// Membership functions of one fuzzy input: a preset name (`preset`'s value when absent) or a
  /// list of {name, shape, params}.
  virtual void membership_functions(const Param& p, fuzzy::InputPartition& v, std::string_view preset) = 0;
  /// A nested mapping (`projection: {...}`); every visit between begin and end belongs to it.
  virtual void begin_section(std::string_view key, std::string_view help) = 0;
  virtual void end_section() = 0;

  /// Number of joints the values are for (0: not known, e.g. when listing parameters).
  [[nodiscard]] virtual std::size_t joints() const noexcept { return 0; }
  /// True when the input gives this key itself (not a default). Only a reader says true.
  [[nodiscard]] virtual bool given(std::string_view key) const { return (void)key, false; }
  /// Reports a problem with a key visited in the current section (readers throw; the other
  /// visitors ignore it: they see defaults, which are valid).
  virtual void fail(std::string_view key, const std::string& what) { (void)key, (void)what; }

  /// An enumeration as a choice among names.
  template <class E>
  void choice(const Param& p, E& v, std::initializer_list<std::pair<const char*, E>> names) {
    std::vector<std::string> allowed;
    std::string current;
    for (const auto& [n, e] : names) {
      allowed.emplace_back(n);
      if (e == v) current = n;
    }
    choice(p, current, allowed);
    for (const auto& [n, e] : names)
      if (current == n) v = e;
  }
};

/// Resizes every per-joint value to `n` joints by repeating joint 1's (a matrix: its (0,0) on
/// the diagonal and (0,1) elsewhere); values that already have n entries stay as they are.
class JointBroadcast final : public ParamVisitor {
 public:
  explicit JointBroadcast(std::size_t n) : n_(n) {}
  void number(const Param&, double&) override {}
  void integer(const Param&, int&, int, int) override {}
  void boolean(const Param&, bool&) override {}
  void choice(const Param&, std::string&, const std::vector<std::string>&) override {}
  using ParamVisitor::choice;
  void joint_vector(const Param& p, Eigen::VectorXd& v) override;
  void joint_matrix(const Param& p, Eigen::MatrixXd& m) override;
  void membership_functions(const Param&, fuzzy::InputPartition&, std::string_view) override {}
  void begin_section(std::string_view, std::string_view) override {}
  void end_section() override {}
  [[nodiscard]] std::size_t joints() const noexcept override { return n_; }

 private:
  std::size_t n_;
};

/// A constructor's range check by the declaration (what the reader checks, for a Config built in
/// code): every number, per-joint value and n × n matrix the visit declares must be finite and in
/// its Range, and with joints() > 0 a per-joint value needs that many entries. Throws ParamError
/// at the key path for the first that does not: "<who>: <key> needs one entry per joint (<n>)" or
/// "<who>: <key> must be > 0" (the Range as Range::bound_text says it). check_declared() visits
/// a Config with it.
class DeclaredRangeCheck final : public ParamVisitor {
 public:
  DeclaredRangeCheck(std::string who, std::size_t joints) : who_(std::move(who)), n_(joints) {}
  void number(const Param& p, double& v) override;
  void integer(const Param&, int&, int, int) override {}
  void boolean(const Param&, bool&) override {}
  void choice(const Param&, std::string&, const std::vector<std::string>&) override {}
  using ParamVisitor::choice;
  void joint_vector(const Param& p, Eigen::VectorXd& v) override;
  void joint_matrix(const Param& p, Eigen::MatrixXd& m) override;
  void membership_functions(const Param&, fuzzy::InputPartition&, std::string_view) override {}
  void begin_section(std::string_view key, std::string_view help) override;
  void end_section() override;
  [[nodiscard]] std::size_t joints() const noexcept override { return n_; }

 private:
  [[noreturn]] void fail_range(const Param& p) const;
  [[nodiscard]] std::string path(const Param& p) const;
  std::string who_;
  std::size_t n_;
  std::vector<std::string> sections_;
};

/// Runs DeclaredRangeCheck over c's declaration (its visit_params), on a copy: a visit may
/// rewrite values (a preset key), the constructor's Config stays as given.
template <class Config>
void check_declared(const Config& c, std::string who, std::size_t joints) {
  Config copy = c;
  DeclaredRangeCheck check(std::move(who), joints);
  visit_params(check, copy);
}

}  // namespace pamctl
