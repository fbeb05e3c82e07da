#pragma once
/// @file tuning_file.hpp
/// The tuning file of `pamctl tune` (docs/tuning.md): gains found by a derivative-free optimiser instead of by
/// trial and error.
///
/// A tuning file names a controller, the parameters to tune (bounds, linear or log scale, one
/// value for every joint or one per joint), a base scenario and the cases to evaluate on (each
/// the base with some keys set: fixed seeds, so the cost of a gain set is deterministic: common
/// random numbers), held-out cases that the objective never sees, an objective built from the
/// metrics (weighted terms, worst case or mean over the cases), constraints, a budget and an
/// algorithm with its seed.
///
/// The optimiser works on x ∈ [0, 1]^n: parameter i's value is lo + x (hi − lo) on a linear scale
/// and lo (hi/lo)^x on a log scale. Constraints are c_k(x) ≤ 0 and are passed to the optimiser as
/// constraints (NLopt: natively or through its augmented Lagrangian; pagmo: its death-penalty
/// transform); the reported optimum is the best evaluation that meets every constraint, never an
/// infeasible one with a good objective.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace pamctl::tune {

/// One tuned variable: a controller key (or one joint's entry of a per-joint key).
struct Variable {
  std::string key;      ///< the controller's parameter key ("lambda", "estimate.P1")
  int joint = -1;       ///< ≥ 0: this joint's entry of a per-joint key; −1: the key's only value
  bool shared = false;  ///< a per-joint key tuned as one value for every joint
  double lo = 0, hi = 1;
  bool log = false;
  double initial = 0;        ///< the base scenario's value (the local algorithms start here)
  std::vector<double> base;  ///< the key's whole value in the base (every joint's for a per-joint key)
  bool base_list = false;    ///< the key holds a list (per joint) rather than one number
  int line = 0;
  [[nodiscard]] std::string name() const;  ///< "lambda", "lambda[1]"
  [[nodiscard]] double value(double x) const;
  [[nodiscard]] double unit(double v) const;  ///< inverse of value()
};

/// A scenario the gains are evaluated on: the base with `set` applied.
struct Case {
  std::string name;
  std::vector<std::pair<std::string, std::string>> set;  ///< key path → YAML value
  int line = 0;
};

enum class Metric { Rmse, MaxAbsE, Iae, TotalVariation, Energy };

/// weight × Σ_j joint_weight_j metric_j over the metrics window (MaxAbsE: from `after` on when
/// after ≥ 0).
struct Term {
  Metric metric = Metric::Rmse;
  double weight = 1;
  double after = -1;                  ///< [s] MaxAbsE only: the max from this time on
  std::vector<double> joint_weights;  ///< one per joint (default 1 each)
};

struct Objective {
  std::vector<Term> terms;
  bool worst = true;  ///< over the cases: the worst (max) case cost, else the mean
};

struct Constraints {
  bool no_abort = true;              ///< no case aborts (divergence, watchdog)
  bool no_safe_state = true;         ///< no case ends in the safe state
  double max_saturated_share = 1.0;  ///< every case's saturated-sample share ≤ this (1: off)
};

struct Tuning {
  std::string name, description, source, file_text;
  std::string controller;
  std::string base_yaml, base_name;  ///< the base scenario (with the controller switched in)
  std::filesystem::path base_dir = ".";
  std::vector<Variable> variables;
  std::vector<std::pair<std::string, std::string>> fixed;  ///< `set`: applied to every case first
  std::vector<Case> cases, held_out;
  Objective objective;
  Constraints constraints;
  std::size_t max_evaluations = 100;
  double max_wall_s = 0;  ///< 0: no wall-time budget
  std::string algorithm;  ///< "nlopt:LN_BOBYQA", "pagmo:cmaes", … (algorithms())
  std::uint64_t seed = 1;
  std::size_t population = 0;  ///< population methods (0: the algorithm's default for n)
  std::size_t dof = 2;
  std::string input;  ///< the plant's command name (TV and energy)
  [[nodiscard]] std::size_t constraint_count() const;
  [[nodiscard]] std::vector<std::string> constraint_names() const;
  /// Identifies the tuning for --resume: FNV-1a of the file text and the base.
  [[nodiscard]] std::string fingerprint() const;
};

/// Parses a tuning file; `base_dir` resolves `base:`. Checks every key against the controller's
/// declared parameters (numeric ones only), the bounds against the parameter's range (by applying
/// both to the base), the cases and held-out cases against the scenario reader, the objective,
/// constraints, budget and algorithm. Throws InputError naming the file, line, key and what is
/// allowed.
Tuning parse_tuning(const std::string& text, const std::string& source, const std::filesystem::path& base_dir);
Tuning load_tuning(const std::filesystem::path& file);

}  // namespace pamctl::tune
