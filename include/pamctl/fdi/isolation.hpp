#pragma once
/// @file isolation.hpp
/// The structured signature table of the fault diagnosis (docs/fault-diagnosis.md "Isolation"):
/// which component the alarmed residuals name. A fault of each component moves a known subset of
/// the residuals, with known signs (Gertler's structured residuals, "Fault Detection and
/// Diagnosis in Engineering Systems", 1998, ch. 6):
///
/// | component            | encoder ν_j | chamber ν_ag,j | chamber ν_an,j | torque r_j | other joints |
/// |----------------------|:-----------:|:--------------:|:--------------:|:----------:|:------------:|
/// | encoder j            |      ×      |                |                |    (×)     |              |
/// | valve j (stuck, blocked) |         |       ±        |       ∓        |    (×)     |              |
/// | muscle j agonist (leak, burst) |   |       −        |                |    (×)     |              |
/// | muscle j antagonist  |             |                |       −        |    (×)     |              |
/// | supply               |             | − on the chamber open to supply, on every joint that draws |  |
/// | coupling j           |             |                |                |     ×      |              |
///
/// (×): moves as a consequence (the muscle torque changes), not used to decide. A chamber
/// alarm with a + sign where one chamber alone moves is a valve's (a spool off its command
/// fills that chamber); a lone − on the chamber the valve opens to the supply is the supply's
/// when the chamber's pressure falls although the model says it fills (a lost supply vents the
/// chamber through the open edge), a leak's otherwise.

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <span>
#include <string_view>

namespace pamctl::fdi {

enum class Component : std::uint8_t { None, Encoder, Valve, MuscleAgonist, MuscleAntagonist, Supply, Coupling };
/// "encoder", "valve", "muscle-agonist", "muscle-antagonist", "supply", "coupling" ("none").
[[nodiscard]] std::string_view to_string(Component c) noexcept;

/// The lost supply's hypotheses: the supply at these shares of its nominal gauge pressure.
inline constexpr double kSupplyLevels[] = {0.0, 0.25, 0.5, 0.75};
inline constexpr std::size_t kSupplyHypotheses = std::size(kSupplyLevels);

/// The one-step hypotheses' sums for one chamber over the samples they ran (ChamberResidual::
/// raw(), lost_delta(), valve_delta(): r, h^s, h^v, in units of the raw residual's σ), what the
/// least-squares comparison of the lost supply, the joint's valve and the chamber's muscle reads
/// (hypothesis_fit()).
struct ChamberEvidence {
  double r = 0.0, rr = 0.0, rv = 0.0, vv = 0.0;
  double rs[kSupplyHypotheses] = {}, ss[kSupplyHypotheses] = {};
  std::size_t samples = 0;
  /// One sample: the raw residual, the supply hypotheses' deltas (kSupplyHypotheses), the valve's.
  void add(double raw, const double* lost, double valve) noexcept {
    r += raw;
    rr += raw * raw;
    for (std::size_t i = 0; i < kSupplyHypotheses; ++i) {
      rs[i] += raw * lost[i];
      ss[i] += lost[i] * lost[i];
    }
    rv += raw * valve;
    vv += valve * valve;
    ++samples;
  }
};

/// What the table reads for one joint over the isolation window: the CUSUM alarms (0: none,
/// else the sign of the change), the valve's supply side (ChamberResidual::supply_side), the
/// sums over the window of the chamber innovations and of the predicted changes, and the
/// hypotheses' evidence per chamber (agonist, antagonist).
struct JointSignature {
  int encoder = 0, agonist = 0, antagonist = 0, torque = 0;
  int supply_side = 0;
  bool frozen = false;  ///< the reading has not changed since before the alarm, after moving
  double nu_sum[2] = {0.0, 0.0}, predicted_sum[2] = {0.0, 0.0};
  ChamberEvidence evidence[2];
};

/// The residual sums of squares of the three explanations of a lone falling chamber f (joint
/// jf, side sf: 0 agonist, 1 antagonist), each fitted with one free parameter over every
/// chamber's evidence: the supply fallen to one of kSupplyLevels, its effect scaled by α ∈ [kSupplyShareMin, 1]
/// (r ≈ α h^s everywhere; the best level), joint jf's valve passing (1 − β) of its flow, β ≥ 0
/// (less flow, or reversed: r ≈ β h^v on its two chambers, 0 elsewhere), the
/// muscle of f leaking at a constant rate δ ≤ 0 (r ≈ δ on f, 0 elsewhere). samples = 0: no
/// evidence (the hypotheses did not run).
struct HypothesisFit {
  double supply = 0.0, valve = 0.0, muscle = 0.0;
  std::size_t samples = 0;
};
[[nodiscard]] HypothesisFit hypothesis_fit(std::span<const JointSignature> joints, std::size_t jf,
                                           std::size_t sf) noexcept;

struct Isolation {
  Component component = Component::None;
  std::size_t joint = 0;  ///< 0-based (supply: the first joint that showed it)
  /// False when the hypotheses' two best explanations lie within the margin (more samples
  /// may tell them apart); the component is then the one the table prefers (the muscle of a
  /// lone falling chamber, the valve of two).
  bool settled = true;
};

/// The supply hypotheses' share α is fitted in [kSupplyShareMin, 1] (a lost supply acts at its
/// level's full effect, give or take the model: a chamber that falls much less is not its).
inline constexpr double kSupplyShareMin = 0.5;

/// The table above over the joints' signatures. None when no alarm is set. `margin` [σ²]: how
/// much better than the muscle (of a lone falling chamber) or than each other (of two) the
/// hypotheses' fits must be to decide.
[[nodiscard]] Isolation isolate(std::span<const JointSignature> joints, double margin = 0.0) noexcept;

}  // namespace pamctl::fdi
