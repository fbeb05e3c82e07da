// The excitation source (control/excitation.hpp): its signals, the safety band, the real-time
// contract, and that the rig drives it in volts (never through the torque inverse).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "pamctl/control/excitation.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/closed_loop.hpp"

using namespace pamctl;

namespace {
const std::string kRigExcitation =
    "plant: {type: pam-rig, initial_q: [0, 0]}\n"
    "reference: {type: sinusoid, offset: [0, 0], amplitude: [0, 0]}\n"
    "sensors: {pressure: false}\n";
}  // namespace

TEST(Excitation, SignalsAreBoundedAndStartLate) {
  for (const auto sig : {ExcitationSignal::Multisine, ExcitationSignal::Chirp, ExcitationSignal::Steps}) {
    ExcitationConfig c;
    c.signal = sig;
    c.start = 1.0;
    const ExcitationSource e(c);
    EXPECT_EQ(e.signal(0, 0.5), 0.0);
    double peak = 0, sq = 0;
    int n = 0;
    for (double t = 1.0; t < 21.0; t += 1e-3, ++n) {
      const double s = e.signal(0, t);
      peak = std::max(peak, std::abs(s));
      sq += s * s;
    }
    EXPECT_LE(peak, 2.5 * c.amplitude[0]) << static_cast<int>(sig);
    EXPECT_GT(std::sqrt(sq / n), 0.2 * c.amplitude[0]) << static_cast<int>(sig);
  }
}

TEST(Excitation, BeyondTheBandItStopsExcitingAndPullsBack) {
  ExcitationConfig c;
  c.band = Eigen::Vector2d(0.3, 0.3);
  c.start = 0.0;
  ExcitationSource e(c);
  Measurement m(2);
  ReferenceSample r(2);
  e.reset(m, r);
  Eigen::VectorXd u(2);
  m.q << 0.4, 0.0;  // joint 1 beyond +0.3
  m.dq << 0.0, 0.0;
  ASSERT_EQ(e.update(0.1, 1e-3, m, r, u), ControlStatus::Ok);
  EXPECT_TRUE(e.returning(0));
  EXPECT_FALSE(e.returning(1));
  EXPECT_DOUBLE_EQ(u[0], -c.return_gain[0] * 0.4);  // pulls toward the centre
  m.q << 0.2, 0.0;                                  // inside the band but above release * band = 0.15: still returning
  (void)e.update(0.2, 1e-3, m, r, u);
  EXPECT_TRUE(e.returning(0));
  m.q << 0.1, 0.0;
  (void)e.update(0.3, 1e-3, m, r, u);
  EXPECT_FALSE(e.returning(0));
  EXPECT_DOUBLE_EQ(u[0], e.signal(0, 0.3) - 0.0);
  m.q << std::nan(""), 0.0;  // no reading: centred valve
  (void)e.update(0.4, 1e-3, m, r, u);
  EXPECT_EQ(u[0], 0.0);
}

TEST(Excitation, RigDrivesItInVoltsAndKeepsTheAnglesInTheBand) {
  const Scenario s =
      parse_scenario(kRigExcitation +
                         "controller: {type: excitation, drive: volts, signal: multisine, band: [0.5, 0.5]}\n"
                         "simulation: {duration: 8}\n",
                     "t.yaml");
  auto c = make_controller(s);
  const auto* d = dynamic_cast<const PamDrive*>(c.get());
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->mode(), DriveMode::Volts);
  auto p = make_plant(s);
  auto ref = make_reference(s);
  const SimulationResult r = simulate(*p, *ref, *c, s.simulation);
  ASSERT_FALSE(r.aborted) << r.abort_reason;
  EXPECT_FALSE(r.safe_state) << r.fault_reason;
  double qmax = 0, umin = 10, umax = 0;
  const auto iq1 = r.log.index("q1"), iq2 = r.log.index("q2"), iu = r.log.index("u1");
  for (std::size_t k = 0; k < r.log.rows(); ++k) {
    qmax = std::max({qmax, std::abs(r.log.at(k, iq1)), std::abs(r.log.at(k, iq2))});
    umin = std::min(umin, r.log.at(k, iu));
    umax = std::max(umax, r.log.at(k, iu));
  }
  EXPECT_LT(qmax, 0.75);              // the band (0.5) plus the overshoot of the return
  EXPECT_GT(umax - umin, 0.5);        // it does excite
  EXPECT_LE(umax, 5.0 + 2.0 + 1e-9);  // limit 2 V around the centre
}

TEST(Excitation, InverseDriveIsRefused) {
  EXPECT_THROW((void)make_controller(
                   parse_scenario(kRigExcitation + "controller: {type: excitation, drive: inverse}\n", "t.yaml")),
               InputError);
}

TEST(Excitation, UpdateAllocatesNothing) {
  const Scenario s =
      parse_scenario(kRigExcitation + "controller: {type: excitation, drive: volts, signal: steps}\n", "t.yaml");
  auto p = make_plant(s);
  auto r = make_reference(s);
  auto c = make_controller(s);
  const auto n = pamctl::testing::closed_loop(*p, *r, *c, 3000, 1e-3);
  EXPECT_EQ(n.allocations, 0u);
  EXPECT_EQ(n.not_ok, 0u);
}

// The shipped excitation scenarios on the nominal rig, their whole duration: no abort, no safe
// state, and the angles within the stated bound (band 0.5 rad; measured maxima 0.72, 0.70 and
// 0.74 rad, docs/identification.md).
TEST(Excitation, IdentificationScenariosStayWithinTheirStatedBound) {
  for (const char* f : {"multisine", "chirp", "steps"}) {
    const Scenario s = load_scenario(std::filesystem::path(PAMCTL_SOURCE_DIR) / "scenarios/identification" /
                                     (std::string(f) + ".yaml"));
    auto p = make_plant(s);
    auto ref = make_reference(s);
    auto c = make_controller(s);
    const SimulationResult r = simulate(*p, *ref, *c, s.simulation);
    ASSERT_FALSE(r.aborted) << f << ": " << r.abort_reason;
    EXPECT_FALSE(r.safe_state) << f << ": " << r.fault_reason;
    double qmax = 0;
    for (const char* q : {"q1", "q2"})
      for (std::size_t k = 0, i = r.log.index(q); k < r.log.rows(); ++k)
        qmax = std::max(qmax, std::abs(r.log.at(k, i)));
    EXPECT_LT(qmax, 0.8) << f;
  }
}
