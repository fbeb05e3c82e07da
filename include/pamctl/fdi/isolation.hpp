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
#include <span>
#include <string_view>

namespace pamctl::fdi {

enum class Component : std::uint8_t { None, Encoder, Valve, MuscleAgonist, MuscleAntagonist, Supply, Coupling };
/// "encoder", "valve", "muscle-agonist", "muscle-antagonist", "supply", "coupling" ("none").
[[nodiscard]] std::string_view to_string(Component c) noexcept;

/// What the table reads for one joint over the isolation window: the CUSUM alarms (0: none,
/// else the sign of the change), the valve's supply side (ChamberResidual::supply_side) and the
/// sums over the window of the chamber innovations and of the predicted changes.
struct JointSignature {
  int encoder = 0, agonist = 0, antagonist = 0, torque = 0;
  int supply_side = 0;
  bool frozen = false;  ///< the reading has not changed since before the alarm, after moving
  double nu_sum[2] = {0.0, 0.0}, predicted_sum[2] = {0.0, 0.0};
};

struct Isolation {
  Component component = Component::None;
  std::size_t joint = 0;  ///< 0-based (supply: the first joint that showed it)
};

/// The table above over the joints' signatures. None when no alarm is set.
[[nodiscard]] Isolation isolate(std::span<const JointSignature> joints) noexcept;

}  // namespace pamctl::fdi
