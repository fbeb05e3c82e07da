// The comedi backend (hw/comedi_hardware.hpp) against FakeComediLink, a test double of the
// comedilib seam (hw/comedi_link.hpp) that models an Advantech PCI-1720 (4 analog outputs,
// 12 bits, ranges 0..5, 0..10, ±5, ±10 V) and a counter subdevice, records every data_write
// and serves scripted counter values, and a digital I/O card for the safety valves' outputs
// (an 8255-style DIO subdevice and a DO subdevice: every dio_bitfield and dio_config_output
// recorded); and the scenario's hardware.comedi section. No card is touched and no timing is
// asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/error.hpp"
#include "pamctl/hw/comedi_hardware.hpp"
#include "pamctl/hw/comedi_link.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/input_files.hpp"
#include "support/rt_options.hpp"

using namespace pamctl;
using namespace pamctl::hw;

namespace {

constexpr double kPi = std::numbers::pi;

// ---- the test double ------------------------------------------------------------------------

struct FakeSubdevice {
  ComediSubdeviceType type = ComediSubdeviceType::AnalogOutput;
  int channels = 0;
  std::uint32_t maxdata = 0;
  std::vector<ComediRange> ranges;  // the same for every channel (none on a digital subdevice)
};

// One board behind one device node.
struct FakeBoard {
  std::vector<FakeSubdevice> subdevices;
};

// A counter-only card: subdevice 0 is 3 counter channels.
FakeBoard counter_board(int bits = 32) {
  FakeBoard b;
  FakeSubdevice c;
  c.type = ComediSubdeviceType::Counter;
  c.channels = 3;
  c.maxdata = bits >= 32 ? 0xFFFFFFFFu : (std::uint32_t{1} << bits) - 1u;
  c.ranges = {{0.0, 1.0, ComediUnit::None}};
  b.subdevices.push_back(c);
  return b;
}

// A PCI-1720 as the fake models it: subdevice 0 analog output, 4 channels, 12 bits, the card's
// four ranges (0..10 V at index 1); `with_counter` adds subdevice 1: 3 counter channels of
// `counter_bits` bits (the real PCI-1720 has no counters: the encoders are on another card).
FakeBoard pci1720(bool with_counter = true, int counter_bits = 32) {
  FakeBoard b;
  FakeSubdevice ao;
  ao.type = ComediSubdeviceType::AnalogOutput;
  ao.channels = 4;
  ao.maxdata = 4095;
  ao.ranges = {{0.0, 5.0, ComediUnit::Volt},
               {0.0, 10.0, ComediUnit::Volt},
               {-5.0, 5.0, ComediUnit::Volt},
               {-10.0, 10.0, ComediUnit::Volt}};
  b.subdevices.push_back(ao);
  if (with_counter) b.subdevices.push_back(counter_board(counter_bits).subdevices[0]);
  return b;
}

// A digital I/O card as the fake models it: subdevice 0 a 24-line DIO (an 8255: lines are
// inputs until configured, and configuring one clears every output line), subdevice 1 a
// 48-line DO (isolated outputs, no direction to set).
FakeBoard dio_board() {
  FakeBoard b;
  FakeSubdevice dio;
  dio.type = ComediSubdeviceType::DigitalIO;
  dio.channels = 24;
  dio.maxdata = 1;
  b.subdevices.push_back(dio);
  FakeSubdevice d_o = dio;
  d_o.type = ComediSubdeviceType::DigitalOutput;
  d_o.channels = 48;
  b.subdevices.push_back(d_o);
  return b;
}

struct Write {
  int device;
  unsigned subdevice, channel, range;
  std::uint32_t raw;
};

struct DioWrite {
  int device;
  unsigned subdevice;
  std::uint32_t mask, bits;
  unsigned base;
  std::size_t ao_writes_before;  // writes.size() when it was made (the D/A values went out first)
};

// What the fake cards hold, shared between the test and the link the backend owns (so the
// record outlives the backend: its destructor's writes are seen).
struct FakeCards {
  std::map<std::string, FakeBoard> nodes;  // device node → board
  std::vector<std::string> opened;         // device index → node
  std::vector<bool> closed;
  std::vector<Write> writes;
  std::vector<DioWrite> dio_writes;
  std::vector<unsigned> dio_outputs;  // lines dio_config_output made outputs (DIO subdevice)
  std::uint64_t lines = 0;            // the digital lines' levels (bit = channel) as last written
  int fail_dio_writes = 0;            // the next this many dio_bitfield calls fail
  bool fail_dio_config = false;
  std::map<unsigned, std::deque<std::uint32_t>> script;  // counter channel → values to serve, in order
  std::map<unsigned, std::uint32_t> counter;             // counter channel → value once the script is used up
  int fail_writes = 0;                                   // the next this many data_writes fail
  int fail_channel = -1;                                 // data_write on this AO channel always fails
  bool fail_reads = false;
  // The trivial plant: each counter read moves counter channel j by gain·(code − 2048) of the
  // last code on AO channel j (valve opening → joint speed).
  bool follow_valves = false;
  double gain = 0.05;
  std::size_t reads = 0;

  // The last raw code written to AO channel `ch` (-1: none).
  [[nodiscard]] long last_code(unsigned ch) const {
    for (auto it = writes.rbegin(); it != writes.rend(); ++it)
      if (it->channel == ch) return it->raw;
    return -1;
  }
  [[nodiscard]] std::size_t writes_on(unsigned ch) const {
    std::size_t k = 0;
    for (const auto& w : writes) k += w.channel == ch;
    return k;
  }
};

class FakeComediLink final : public ComediLink {
 public:
  explicit FakeComediLink(std::shared_ptr<FakeCards> cards) : c_(std::move(cards)) {
    c_->writes.reserve(1 << 16);
    c_->dio_writes.reserve(1 << 14);
  }

  Device open(const std::string& node) override {
    if (!c_->nodes.count(node)) {
      err_ = "No such file or directory";
      return kNoDevice;
    }
    c_->opened.push_back(node);
    c_->closed.push_back(false);
    return static_cast<Device>(c_->opened.size() - 1);
  }
  void close(Device dev) noexcept override {
    if (valid(dev)) c_->closed[static_cast<std::size_t>(dev)] = true;
  }
  int find_subdevice_by_type(Device dev, ComediSubdeviceType type, unsigned start) override {
    const FakeBoard* b = board(dev);
    if (!b) return -1;
    for (std::size_t s = start; s < b->subdevices.size(); ++s)
      if (b->subdevices[s].type == type) return static_cast<int>(s);
    err_ = "no subdevice of that type";
    return -1;
  }
  int n_channels(Device dev, unsigned subd) override {
    const FakeSubdevice* s = subdevice(dev, subd);
    return s ? s->channels : -1;
  }
  std::uint32_t maxdata(Device dev, unsigned subd, unsigned chan) override {
    const FakeSubdevice* s = subdevice(dev, subd);
    return s && static_cast<int>(chan) < s->channels ? s->maxdata : 0u;
  }
  int n_ranges(Device dev, unsigned subd, unsigned chan) override {
    const FakeSubdevice* s = subdevice(dev, subd);
    return s && static_cast<int>(chan) < s->channels ? static_cast<int>(s->ranges.size()) : -1;
  }
  bool range(Device dev, unsigned subd, unsigned chan, unsigned r, ComediRange& out) override {
    const FakeSubdevice* s = subdevice(dev, subd);
    if (!s || static_cast<int>(chan) >= s->channels || r >= s->ranges.size()) return false;
    out = s->ranges[r];
    return true;
  }
  bool data_write(Device dev, unsigned subd, unsigned chan, unsigned r, std::uint32_t raw) noexcept override {
    const FakeSubdevice* s = subdevice(dev, subd);
    if (!s || s->type != ComediSubdeviceType::AnalogOutput || static_cast<int>(chan) >= s->channels ||
        r >= s->ranges.size() || raw > s->maxdata) {
      err_ = "Invalid argument";
      return false;
    }
    if (c_->fail_writes > 0 || static_cast<int>(chan) == c_->fail_channel) {
      if (c_->fail_writes > 0) --c_->fail_writes;
      err_ = "Input/output error";
      return false;
    }
    c_->writes.push_back({dev, subd, chan, r, raw});
    return true;
  }
  bool data_read(Device dev, unsigned subd, unsigned chan, unsigned /*r*/, std::uint32_t& raw) noexcept override {
    const FakeSubdevice* s = subdevice(dev, subd);
    if (c_->fail_reads || !s || s->type != ComediSubdeviceType::Counter || static_cast<int>(chan) >= s->channels) {
      err_ = "Input/output error";
      return false;
    }
    ++c_->reads;
    auto& q = c_->script[chan];
    if (!q.empty()) {
      c_->counter[chan] = q.front();
      q.pop_front();
    } else if (c_->follow_valves) {
      const long code = c_->last_code(chan);
      const double step = code < 0 ? 0.0 : c_->gain * static_cast<double>(code - 2048);
      c_->counter[chan] += static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(step)));
    }
    raw = c_->counter[chan] & s->maxdata;
    return true;
  }
  bool dio_config_output(Device dev, unsigned subd, unsigned chan) override {
    const FakeSubdevice* s = subdevice(dev, subd);
    if (c_->fail_dio_config || !s || s->type != ComediSubdeviceType::DigitalIO ||
        static_cast<int>(chan) >= s->channels) {
      err_ = "Invalid argument";
      return false;
    }
    c_->dio_outputs.push_back(chan);
    c_->lines = 0;  // an 8255's mode set clears its output latches
    return true;
  }
  bool dio_bitfield(Device dev, unsigned subd, std::uint32_t mask, std::uint32_t bits,
                    unsigned base) noexcept override {
    const FakeSubdevice* s = subdevice(dev, subd);
    bool ok = s && (s->type == ComediSubdeviceType::DigitalOutput || s->type == ComediSubdeviceType::DigitalIO);
    for (unsigned i = 0; ok && i < 32; ++i) {
      if (!(mask >> i & 1u)) continue;
      const unsigned ch = base + i;
      ok = static_cast<int>(ch) < s->channels;
      if (ok && s->type == ComediSubdeviceType::DigitalIO) {  // an input line is not driven
        bool out = false;
        for (const unsigned o : c_->dio_outputs) out = out || o == ch;
        ok = out;
      }
    }
    if (!ok) {
      err_ = "Invalid argument";
      return false;
    }
    if (c_->fail_dio_writes > 0) {
      --c_->fail_dio_writes;
      err_ = "Input/output error";
      return false;
    }
    c_->dio_writes.push_back({dev, subd, mask, bits, base, c_->writes.size()});
    const std::uint64_t m = std::uint64_t{mask} << base;
    c_->lines = (c_->lines & ~m) | ((std::uint64_t{bits} << base) & m);
    return true;
  }
  const char* error() const noexcept override { return err_; }

 private:
  [[nodiscard]] bool valid(Device dev) const {
    return dev >= 0 && static_cast<std::size_t>(dev) < c_->opened.size() && !c_->closed[static_cast<std::size_t>(dev)];
  }
  const FakeBoard* board(Device dev) const {
    return valid(dev) ? &c_->nodes.at(c_->opened[static_cast<std::size_t>(dev)]) : nullptr;
  }
  const FakeSubdevice* subdevice(Device dev, unsigned subd) const {
    const FakeBoard* b = board(dev);
    return b && subd < b->subdevices.size() ? &b->subdevices[subd] : nullptr;
  }
  std::shared_ptr<FakeCards> c_;
  const char* err_ = "";
};

// ---- fixtures ---------------------------------------------------------------------------------

// The rig as the comedi backend runs it: encoders and valves only (no pressure sensors), so the
// controller drives the valves in volts (pam_drive.hpp), as the paper runs EAFSMC.
Scenario rig_scenario(const std::string& extra = "sensors: {pressure: false}\n") {
  return parse_scenario("plant: {type: pam-rig}\ncontroller: {type: eafsmc, drive: volts}\n" + extra,
                        "comedi-test.yaml");
}

struct Rig {
  Scenario s = rig_scenario();
  std::unique_ptr<Plant> plant = make_plant(s);
  ComediConfig cfg;
  std::shared_ptr<FakeCards> cards = std::make_shared<FakeCards>();
  Rig() { cards->nodes["/dev/comedi0"] = pci1720(); }
  std::unique_ptr<ComediHardware> make() {
    return std::make_unique<ComediHardware>(*plant, s.simulation, cfg, std::make_unique<FakeComediLink>(cards));
  }
  // Configured and activated.
  std::unique_ptr<ComediHardware> active() {
    auto hw = make();
    EXPECT_EQ(hw->configure(), CallbackReturn::Success) << hw->problem();
    EXPECT_EQ(hw->activate(), CallbackReturn::Success) << hw->problem();
    return hw;
  }
  // problem() of a configure that must fail.
  std::string refusal() {
    auto hw = make();
    EXPECT_EQ(hw->configure(), CallbackReturn::Failure);
    EXPECT_EQ(hw->lifecycle(), Lifecycle::Unconfigured);
    return hw->problem();
  }
  // The rt-loop tests' scenario: 0.3 s, metrics from the start; its plant.
  void loop_scenario() {
    s = with_settings(rig_scenario(), {{"simulation.duration", "0.3"}, {"metrics.from", "0"}}, "comedi-loop");
    plant = make_plant(s);
  }
  // run_rt_loop over hw with the scenario's reference and controller, free-running.
  RtResult run_loop(HardwareInterface& hw) {
    auto ref = make_reference(s);
    auto ctrl = make_controller(s);
    return run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, pamctl::test::free_running());
  }
  // 16-bit counters on the analog card, and the fake's own maps filled first, before an
  // allocation count: only the backend is counted.
  void counting_cards() {
    cfg.counter_bits = 16;
    cards->nodes["/dev/comedi0"] = pci1720(true, 16);
    cards->counter[0] = 0;
    cards->counter[1] = 0;
    cards->script[0];
    cards->script[1];
    cards->follow_valves = true;
  }
};

// The rig with its safety valves on a digital I/O card at /dev/comedi1 (dio_board): joint j's
// vent valve on line j, its equalise valve on line 2 + j, of the first digital subdevice (the DIO).
struct SafetyRig : Rig {
  SafetyRig() {
    cards->nodes["/dev/comedi1"] = dio_board();
    cfg.dio_device = "/dev/comedi1";
    cfg.vent_channels = {0, 1};
    cfg.equalise_channels = {2, 3};
  }
  [[nodiscard]] std::uint32_t last_bits() const {
    EXPECT_FALSE(cards->dio_writes.empty());
    return cards->dio_writes.empty() ? 0xDEADu : cards->dio_writes.back().bits;
  }
  // The loop scenario with supervisor.safe_action vent, and joint 1's encoder jumping 20000
  // counts (8.7 rad) at the 51st reading (sample 50): the limit checks trip.
  void vent_on_an_encoder_jump() {
    loop_scenario();
    s.simulation.safe_action.checks = SafeAction::Vent;
    plant = make_plant(s);
    cards->script[0] = std::deque<std::uint32_t>(50, 0u);
    cards->script[0].push_back(20000u);
  }
};

// The backend with an allocation count over the loop's cycle: from the 11th read (sample 10, both
// joints) to the loop's stop (its safe-command write, period 0), as RtLoop's counting backend.
class CountingComediHardware : public ComediHardware {
 public:
  using ComediHardware::ComediHardware;
  std::size_t allocations = 0;
  bool counted = false;

 protected:
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override {
    if (++reads_ == 11) counter_.emplace();
    return ComediHardware::on_read(t, period, states);
  }
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override {
    const ReturnType r = ComediHardware::on_write(t, period, commands);
    if (period == 0.0 && counter_) {
      allocations = counter_->count();
      counted = true;
      counter_.reset();
    }
    return r;
  }

 private:
  std::size_t reads_ = 0;
  std::optional<pamctl::testing::AllocationCounter> counter_;
};

void set_valves(ComediHardware& hw, double v1, double v2) {
  hw.commands()[0] = v1;
  hw.commands()[1] = v2;
}

}  // namespace

// ---- scaling, mapping, ranges -----------------------------------------------------------------

TEST(Comedi, ConfigureFindsTheZeroToTenVoltRangeAndDeclaresTheInterfaces) {
  Rig rig;
  auto hw = rig.make();
  ASSERT_EQ(hw->configure(), CallbackReturn::Success) << hw->problem();
  ASSERT_EQ(hw->outputs().size(), 2u);
  for (const auto& o : hw->outputs()) {
    EXPECT_EQ(o.range, 1u);  // index 1 of 0..5, 0..10, ±5, ±10 V
    EXPECT_EQ(o.min, 0.0);
    EXPECT_EQ(o.max, 10.0);
    EXPECT_EQ(o.maxdata, 4095u);
  }
  ASSERT_EQ(hw->state_interfaces().size(), 2u);
  EXPECT_EQ(hw->state_interfaces()[0].name, "joint1/position");
  EXPECT_EQ(hw->state_interfaces()[1].name, "joint2/position");
  ASSERT_EQ(hw->command_interfaces().size(), 2u);
  EXPECT_EQ(hw->command_interfaces()[0].name, "joint1/valve");
  EXPECT_EQ(hw->command_interfaces()[1].unit, "V");
  EXPECT_EQ(hw->safe_command()[0], 5.0);
  EXPECT_EQ(hw->safe_command()[1], 5.0);
  // One device opened (encoders on the same node), and the valves centred at configure.
  EXPECT_EQ(rig.cards->opened.size(), 1u);
  EXPECT_EQ(rig.cards->last_code(0), 2048);
  EXPECT_EQ(rig.cards->last_code(1), 2048);
}

TEST(Comedi, VoltsToCodeRoundsToNearestAndClamps) {
  Rig rig;
  auto hw = rig.active();
  // Rule: raw = round((v - min) / (max - min) * maxdata), half away from zero, so 5 V (2047.5) → 2048.
  EXPECT_EQ(hw->volts_to_raw(0, 0.0), 0u);
  EXPECT_EQ(hw->volts_to_raw(0, 10.0), 4095u);
  EXPECT_EQ(hw->volts_to_raw(0, 5.0), 2048u);
  EXPECT_EQ(hw->volts_to_raw(0, 2.5), 1024u);   // 1023.75
  EXPECT_EQ(hw->volts_to_raw(0, 1.0e-3), 0u);   // 0.41
  EXPECT_EQ(hw->volts_to_raw(0, 12.0), 4095u);  // clamped to volt_limits
  EXPECT_EQ(hw->volts_to_raw(0, -3.0), 0u);
  EXPECT_EQ(hw->volts_to_raw(0, std::nan("")), 2048u);  // never sent: the safe volts
  set_valves(*hw, 0.0, 10.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->last_code(0), 0);
  EXPECT_EQ(rig.cards->last_code(1), 4095);
  set_valves(*hw, 11.0, -1.0);
  ASSERT_EQ(hw->write(0.01, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->last_code(0), 4095);
  EXPECT_EQ(rig.cards->last_code(1), 0);
  EXPECT_EQ(rig.cards->writes.back().range, 1u);
}

TEST(Comedi, NarrowerVoltLimitsClampBeforeScaling) {
  Rig rig;
  rig.cfg.volt_min = 1.0;
  rig.cfg.volt_max = 9.0;
  auto hw = rig.active();
  set_valves(*hw, 0.0, 10.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->last_code(0), 410);   // 1 V: 409.5 → 410
  EXPECT_EQ(rig.cards->last_code(1), 3686);  // 9 V: 3685.5 → 3686
}

TEST(Comedi, ExplicitBipolarRangeScalesOverItsSpan) {
  Rig rig;
  rig.cfg.ao_range = 3;  // ±10 V
  auto hw = rig.active();
  EXPECT_EQ(hw->outputs()[0].range, 3u);
  EXPECT_EQ(hw->volts_to_raw(0, 5.0), 3071u);  // (15 / 20) · 4095 = 3071.25
  EXPECT_EQ(hw->volts_to_raw(0, 0.0), 2048u);  // 2047.5
  set_valves(*hw, 10.0, 0.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->last_code(0), 4095);
  EXPECT_EQ(rig.cards->writes.back().range, 3u);
}

TEST(Comedi, JointsWriteTheChannelsTheConfigNames) {
  Rig rig;
  rig.cfg.ao_channels = {3, 1};
  auto hw = rig.active();
  rig.cards->writes.clear();
  set_valves(*hw, 2.0, 8.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  ASSERT_EQ(rig.cards->writes.size(), 2u);
  EXPECT_EQ(rig.cards->writes[0].channel, 3u);  // joint 1
  EXPECT_EQ(rig.cards->writes[0].raw, 819u);    // 2 V: 819
  EXPECT_EQ(rig.cards->writes[1].channel, 1u);  // joint 2
  EXPECT_EQ(rig.cards->writes[1].raw, 3276u);   // 8 V: 3276
  EXPECT_EQ(rig.cards->writes_on(0), 0u);
  EXPECT_EQ(rig.cards->writes_on(2), 0u);
  EXPECT_EQ(rig.cards->writes[0].subdevice, 0u);
}

// ---- encoders ---------------------------------------------------------------------------------

TEST(Comedi, CountsBecomeAnglesWithSignAndOffset) {
  Rig rig;
  rig.cfg.counter_channels = {2, 0};
  rig.cfg.sign = {1, -1};
  rig.cfg.zero_offset = {0.0, 0.25};
  rig.cards->script[2] = {3600, 7200, 0xFFFFFFFFu - 3599u};  // +1/4 rev, +1/2, then −3600 (signed)
  rig.cards->script[0] = {14400, 0};
  auto hw = rig.active();
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], kPi / 2, 1e-12);
  EXPECT_NEAR(hw->states()[1], 0.25 - 2 * kPi, 1e-12);  // sign −1: one revolution forward is −2π
  ASSERT_EQ(hw->read(0.01, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], kPi, 1e-12);
  EXPECT_NEAR(hw->states()[1], 0.25, 1e-12);
  ASSERT_EQ(hw->read(0.02, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], -kPi / 2, 1e-12);  // the step 7200 → −3600 goes down through 0
}

TEST(Comedi, CountsPerRevScaleTheAngle) {
  Rig rig;
  rig.cfg.counts_per_rev = 4000;
  rig.cards->script[0] = {1000};
  rig.cards->script[1] = {static_cast<std::uint32_t>(-2000)};
  auto hw = rig.active();
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], kPi / 2, 1e-12);
  EXPECT_NEAR(hw->states()[1], -kPi, 1e-12);  // a first reading is a two's-complement count
}

TEST(Comedi, NarrowCounterWrapsAroundAndIsUnwrapped) {
  Rig rig;
  rig.cards->nodes["/dev/comedi0"] = pci1720(true, 16);
  rig.cfg.counter_bits = 16;
  // 16 bits: 65530 is −6; +10 wraps to 4; then forwards over many wraps, 30000 counts a step.
  rig.cards->script[0] = {65530, 4, 30004, 60004, 24468, 54468};
  rig.cards->script[1] = {10, 65535, 0};
  auto hw = rig.active();
  const double per = 2 * kPi / 14400.0;
  const std::vector<double> want0{-6, 4, 30004, 60004, 90004, 120004};
  const std::vector<double> want1{10, -1, 0};
  for (std::size_t k = 0; k < want0.size(); ++k) {
    ASSERT_EQ(hw->read(0.01 * static_cast<double>(k), 0.01), ReturnType::Ok);
    EXPECT_NEAR(hw->states()[0], want0[k] * per, 1e-9) << "read " << k;
    if (k < want1.size()) {
      EXPECT_NEAR(hw->states()[1], want1[k] * per, 1e-9) << "read " << k;
    }
  }
}

TEST(Comedi, ThirtyTwoBitCounterWrapsAroundAndIsUnwrapped) {
  Rig rig;
  rig.cards->script[0] = {0x7FFFFFF0u, 0x80000010u, 0x7FFFFFF0u};  // across the signed boundary and back
  rig.cards->script[1] = {0xFFFFFFF0u, 0x00000010u};               // −16 → +16 through 0
  auto hw = rig.active();
  const double per = 2 * kPi / 14400.0;
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], 2147483632.0 * per, 1e-6);
  EXPECT_NEAR(hw->states()[1], -16 * per, 1e-12);
  ASSERT_EQ(hw->read(0.01, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], 2147483664.0 * per, 1e-6);  // past 2^31 − 1: no jump to −2^31
  EXPECT_NEAR(hw->states()[1], 16 * per, 1e-12);
  ASSERT_EQ(hw->read(0.02, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], 2147483632.0 * per, 1e-6);
}

TEST(Comedi, ActivateRestartsTheUnwrapping) {
  Rig rig;
  rig.cards->script[0] = {100, 200, 50};
  auto hw = rig.active();
  const double per = 2 * kPi / 14400.0;
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  ASSERT_EQ(hw->read(0.01, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], 200 * per, 1e-12);
  ASSERT_EQ(hw->deactivate(), CallbackReturn::Success);
  ASSERT_EQ(hw->activate(), CallbackReturn::Success);
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[0], 50 * per, 1e-12);
}

TEST(Comedi, EncodersOnASeparateCounterCard) {
  Rig rig;
  rig.cards->nodes["/dev/comedi0"] = pci1720(false);
  rig.cards->nodes["/dev/comedi1"] = counter_board();
  rig.cfg.encoder_device = "/dev/comedi1";
  rig.cards->script[1] = {7200};
  auto hw = rig.active();
  ASSERT_EQ(rig.cards->opened.size(), 2u);
  EXPECT_EQ(rig.cards->opened[1], "/dev/comedi1");
  ASSERT_EQ(hw->read(0.0, 0.01), ReturnType::Ok);
  EXPECT_NEAR(hw->states()[1], kPi, 1e-12);
  hw.reset();
  EXPECT_TRUE(rig.cards->closed[0]);
  EXPECT_TRUE(rig.cards->closed[1]);
}

// ---- refusals ---------------------------------------------------------------------------------

TEST(Comedi, RefusesACardWithoutAZeroToTenVoltRange) {
  Rig rig;
  rig.cards->nodes["/dev/comedi0"].subdevices[0].ranges = {{0.0, 5.0, ComediUnit::Volt}, {-5.0, 5.0, ComediUnit::Volt}};
  const std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_range"), std::string::npos) << why;
  EXPECT_NE(why.find("no 0..10 V range"), std::string::npos) << why;
  EXPECT_NE(why.find("0: [0, 5] V, 1: [-5, 5] V"), std::string::npos) << why;
  EXPECT_TRUE(rig.cards->writes.empty());  // nothing written to a card that does not fit
  EXPECT_TRUE(rig.cards->closed[0]);
}

TEST(Comedi, RefusesANamedRangeThatDoesNotHoldTheVoltLimits) {
  Rig rig;
  rig.cfg.ao_range = 0;  // 0..5 V
  std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_range"), std::string::npos) << why;
  EXPECT_NE(why.find("does not hold volt_limits"), std::string::npos) << why;
  rig.cfg.ao_range = 7;
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_range: range 7"), std::string::npos) << why;
}

TEST(Comedi, RefusesChannelsTheCardDoesNotHave) {
  Rig rig;
  rig.cfg.ao_channels = {0, 4};
  std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_channels"), std::string::npos) << why;
  EXPECT_NE(why.find("joint 2 on channel 4"), std::string::npos) << why;
  EXPECT_NE(why.find("has 4 channels"), std::string::npos) << why;
  rig.cfg.ao_channels = {0, 1};
  rig.cfg.counter_channels = {0, 3};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.counter_channels"), std::string::npos) << why;
  EXPECT_NE(why.find("has 3 channels"), std::string::npos) << why;
}

TEST(Comedi, RefusesAJointCountOtherThanThePlants) {
  Rig rig;
  rig.cfg.ao_channels = {0, 1, 2};
  rig.cfg.counter_channels = {0, 1, 2};
  rig.cfg.sign = {1, 1, 1};
  rig.cfg.zero_offset = {0, 0, 0};
  const std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_channels"), std::string::npos) << why;
  EXPECT_NE(why.find("3 channels for a plant with 2 joints"), std::string::npos) << why;
  EXPECT_TRUE(rig.cards->opened.empty());
}

TEST(Comedi, RefusesATorquePlant) {
  Rig rig;
  rig.s = parse_scenario("plant: {type: two-link}\n", "arm.yaml");
  rig.plant = make_plant(rig.s);
  const std::string why = rig.refusal();
  EXPECT_NE(why.find("drives proportional valves"), std::string::npos) << why;
  EXPECT_NE(why.find("torques"), std::string::npos) << why;
}

TEST(Comedi, RefusesPressureSensors) {
  Rig rig;
  rig.s = rig_scenario("sensors: {pressure: true}\n");
  rig.plant = make_plant(rig.s);
  const std::string why = rig.refusal();
  EXPECT_NE(why.find("sensors.pressure"), std::string::npos) << why;
}

TEST(Comedi, RefusesMissingDevicesAndSubdevices) {
  Rig rig;
  rig.cfg.device = "/dev/comedi7";
  std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.device: cannot open '/dev/comedi7': No such file or directory"),
            std::string::npos)
      << why;
  rig.cfg.device = "/dev/comedi0";
  rig.cfg.encoder_device = "/dev/comedi0";
  rig.cards->nodes["/dev/comedi0"] = pci1720(false);  // the real PCI-1720: no counters
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.counter_subdevice"), std::string::npos) << why;
  EXPECT_NE(why.find("no counter subdevice"), std::string::npos) << why;
  rig.cards->nodes["/dev/comedi0"] = pci1720();
  rig.cfg.ao_subdevice = 1;  // the counter
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.ao_subdevice: subdevice 1"), std::string::npos) << why;
  rig.cfg.ao_subdevice = 0;
  rig.cfg.counter_subdevice = 0;
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.counter_subdevice: subdevice 0"), std::string::npos) << why;
  rig.cfg.counter_subdevice = 1;
  rig.cfg.encoder_device = "/dev/comedi9";
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.encoder_device"), std::string::npos) << why;
}

TEST(Comedi, RefusesMoreCounterBitsThanTheCounterHas) {
  Rig rig;
  rig.cards->nodes["/dev/comedi0"] = pci1720(true, 24);
  const std::string why = rig.refusal();  // counter_bits 32 by default
  EXPECT_NE(why.find("hardware.comedi.counter_bits"), std::string::npos) << why;
  rig.cfg.counter_bits = 24;
  auto hw = rig.make();
  EXPECT_EQ(hw->configure(), CallbackReturn::Success) << hw->problem();
}

TEST(Comedi, MakeComediHardwareReportsTheDeviceOrThatItIsNotBuilt) {
  // No card here: with comedilib, opening the node fails and the error names the key.
  Rig rig;
  rig.cfg.device = "/dev/pamctl-no-such-comedi-node";
  try {
    (void)make_comedi_hardware(*rig.plant, rig.s.simulation, rig.cfg);
    FAIL() << "no card, yet make_comedi_hardware returned";
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (comedi_built())
      EXPECT_NE(what.find("hardware.comedi.device: cannot open '/dev/pamctl-no-such-comedi-node'"), std::string::npos)
          << what;
    else
      EXPECT_NE(what.find("no comedi backend"), std::string::npos) << what;
  }
}

// ---- the safe state ---------------------------------------------------------------------------

TEST(Comedi, DeactivateWritesTheSafeVoltsOnEveryMappedChannel) {
  Rig rig;
  rig.cfg.ao_channels = {2, 3};
  auto hw = rig.active();
  set_valves(*hw, 9.0, 1.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->last_code(2), 3686);
  ASSERT_EQ(hw->deactivate(), CallbackReturn::Success);
  EXPECT_EQ(rig.cards->last_code(2), 2048);
  EXPECT_EQ(rig.cards->last_code(3), 2048);
  EXPECT_EQ(rig.cards->writes_on(0) + rig.cards->writes_on(1), 0u);
  EXPECT_EQ(hw->write(0.01, 0.01), ReturnType::Error);  // refused when inactive
}

TEST(Comedi, ReportErrorWritesTheSafeVoltsEvenWhenAWriteFails) {
  Rig rig;
  auto hw = rig.active();
  set_valves(*hw, 9.0, 1.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  rig.cards->fail_writes = 1;  // the base class's safe-command write fails on joint 1 (transient)
  EXPECT_EQ(hw->report_error(), CallbackReturn::Success);
  EXPECT_EQ(hw->lifecycle(), Lifecycle::Error);
  EXPECT_EQ(rig.cards->last_code(0), 2048);  // on_error wrote it again
  EXPECT_EQ(rig.cards->last_code(1), 2048);
}

TEST(Comedi, ADeadChannelDoesNotKeepTheOthersFromTheSafeState) {
  Rig rig;
  auto hw = rig.active();
  set_valves(*hw, 9.0, 9.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  rig.cards->fail_channel = 0;
  EXPECT_EQ(hw->report_error(), CallbackReturn::Error);  // channel 0 stays dead
  EXPECT_EQ(hw->lifecycle(), Lifecycle::Error);
  EXPECT_EQ(rig.cards->last_code(1), 2048);
  EXPECT_NE(hw->trouble().find("channel 0 failed: Input/output error"), std::string::npos) << hw->trouble();
}

TEST(Comedi, DestructionWhileActiveLeavesTheValvesCentred) {
  Rig rig;
  rig.cfg.ao_channels = {1, 3};
  rig.cfg.safe_volts = 5.5;  // a calibrated centre
  auto hw = rig.active();
  set_valves(*hw, 0.0, 10.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  hw.reset();
  EXPECT_EQ(rig.cards->last_code(1), 2252);  // 5.5 V: 2252.25
  EXPECT_EQ(rig.cards->last_code(3), 2252);
  EXPECT_TRUE(rig.cards->closed[0]);
}

TEST(Comedi, AFailingWriteOrReadInTheCycleReturnsError) {
  Rig rig;
  auto hw = rig.active();
  rig.cards->fail_writes = 1;
  set_valves(*hw, 6.0, 7.0);
  EXPECT_EQ(hw->write(0.0, 0.01), ReturnType::Error);
  EXPECT_NE(hw->trouble().find("analog-output write on channel 0 failed"), std::string::npos) << hw->trouble();
  EXPECT_EQ(rig.cards->last_code(1), 2867);  // the other channel was still written (7 V)
  EXPECT_EQ(hw->write(0.01, 0.01), ReturnType::Ok);
  rig.cards->fail_reads = true;
  EXPECT_EQ(hw->read(0.02, 0.01), ReturnType::Error);
  EXPECT_NE(hw->trouble().find("counter read on channel 0 failed"), std::string::npos) << hw->trouble();
  hw->commands()[0] = std::nan("");
  rig.cards->fail_reads = false;
  EXPECT_EQ(hw->write(0.03, 0.01), ReturnType::Error);  // a non-finite command is not sent
  EXPECT_EQ(rig.cards->last_code(0), 2048);
}

TEST(Comedi, ReadAndWriteAllocateNothingEvenWhenTheyFail) {
  Rig rig;
  rig.counting_cards();
  auto hw = rig.active();
  std::size_t allocations = 0;
  {
    pamctl::testing::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      hw->commands()[0] = 5.0 + 4.0 * std::sin(0.01 * k);
      hw->commands()[1] = 12.0 - 0.02 * k;  // through the clamp
      (void)hw->read(0.001 * k, 0.001);
      (void)hw->write(0.001 * k, 0.001);
    }
    rig.cards->fail_writes = 2;
    rig.cards->fail_reads = true;
    (void)hw->read(1.0, 0.001);
    (void)hw->write(1.0, 0.001);
    hw->commands()[0] = std::nan("");
    (void)hw->write(1.0, 0.001);
    (void)hw->report_error();
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_FALSE(hw->trouble().empty());
  EXPECT_EQ(rig.cards->last_code(0), 2048);
}

// ---- the safety valves' digital outputs -------------------------------------------------------

TEST(ComediSafety, WithoutTheKeysThereIsNoDigitalIoAndOnlyHold) {
  Rig rig;
  rig.cards->nodes["/dev/comedi1"] = dio_board();
  auto hw = rig.active();
  EXPECT_TRUE(hw->has_safety(SafeAction::Hold));
  EXPECT_FALSE(hw->has_safety(SafeAction::Vent));
  EXPECT_FALSE(hw->has_safety(SafeAction::Equalise));
  EXPECT_TRUE(hw->set_safety(0, SafeAction::Hold));
  EXPECT_FALSE(hw->set_safety(0, SafeAction::Vent));
  EXPECT_FALSE(hw->set_safety(1, SafeAction::Equalise));
  set_valves(*hw, 6.0, 4.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  ASSERT_EQ(hw->deactivate(), CallbackReturn::Success);
  EXPECT_EQ(hw->safety_bits(), 0u);
  EXPECT_TRUE(rig.cards->dio_writes.empty());
  EXPECT_TRUE(rig.cards->dio_outputs.empty());
  EXPECT_EQ(rig.cards->opened.size(), 1u);  // /dev/comedi1 not opened
}

TEST(ComediSafety, ConfigureMakesTheLinesOutputsAndWritesHold) {
  SafetyRig rig;
  auto hw = rig.make();
  ASSERT_EQ(hw->configure(), CallbackReturn::Success) << hw->problem();
  ASSERT_EQ(rig.cards->opened.size(), 2u);
  EXPECT_EQ(rig.cards->opened[1], "/dev/comedi1");
  EXPECT_EQ(rig.cards->dio_outputs, (std::vector<unsigned>{0, 1, 2, 3}));  // the DIO subdevice (0) was found first
  ASSERT_EQ(rig.cards->dio_writes.size(), 1u);
  const DioWrite& w = rig.cards->dio_writes[0];
  EXPECT_EQ(w.device, 1);
  EXPECT_EQ(w.subdevice, 0u);
  EXPECT_EQ(w.mask, 0b1111u);
  EXPECT_EQ(w.bits, 0u);  // hold: every safety valve closed
  EXPECT_EQ(w.base, 0u);
  EXPECT_TRUE(hw->has_safety(SafeAction::Vent));
  EXPECT_TRUE(hw->has_safety(SafeAction::Equalise));
  hw.reset();
  EXPECT_TRUE(rig.cards->closed[1]);
}

TEST(ComediSafety, EachActionLatchesItsLineAndTheNextWriteSendsIt) {
  SafetyRig rig;
  auto hw = rig.active();
  const std::size_t after_activate = rig.cards->dio_writes.size();
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Vent));
  EXPECT_EQ(rig.cards->dio_writes.size(), after_activate);  // latched only: no I/O in set_safety
  EXPECT_EQ(hw->safety_bits(), 0b0001u);
  set_valves(*hw, 5.0, 5.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  ASSERT_EQ(rig.cards->dio_writes.size(), after_activate + 1);  // one digital write per write()
  EXPECT_EQ(rig.last_bits(), 0b0001u);                          // line 0: joint 1's vent
  EXPECT_EQ(rig.cards->dio_writes.back().mask, 0b1111u);
  EXPECT_EQ(rig.cards->dio_writes.back().ao_writes_before, rig.cards->writes.size());  // after the D/A values
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Equalise));
  ASSERT_EQ(hw->write(0.01, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b1001u);  // + line 3: joint 2's equalise
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Vent));
  ASSERT_EQ(hw->write(0.02, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b0011u);  // joint 2 from equalise to vent: never both lines
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Equalise));
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Hold));
  ASSERT_EQ(hw->write(0.03, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b0100u);
  EXPECT_FALSE(hw->set_safety(2, SafeAction::Vent));  // no such joint
  EXPECT_TRUE(hw->set_safety(2, SafeAction::Hold));
  EXPECT_EQ(hw->safety_bits(), 0b0100u);
  EXPECT_EQ(rig.cards->lines, 0b0100u);
}

TEST(ComediSafety, ActiveLowInvertsEveryLine) {
  SafetyRig rig;
  rig.cfg.dio_active_low = true;
  auto hw = rig.active();
  EXPECT_EQ(rig.last_bits(), 0b1111u);  // hold: every line high, no valve energised
  EXPECT_EQ(rig.cards->lines, 0b1111u);
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Vent));
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b1101u);  // line 1 low: joint 2's vent valve energised
  EXPECT_EQ(hw->safety_bits(), 0b0010u);
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Equalise));
  ASSERT_EQ(hw->write(0.01, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b1001u);
}

TEST(ComediSafety, VentOnlyRefusesEqualiseAndHoldsTheJoint) {
  SafetyRig rig;
  rig.cfg.equalise_channels.clear();
  rig.cfg.vent_channels = {5, 7};
  auto hw = rig.active();
  EXPECT_EQ(rig.cards->dio_writes.back().mask, 0b1010'0000u);
  EXPECT_TRUE(hw->has_safety(SafeAction::Vent));
  EXPECT_FALSE(hw->has_safety(SafeAction::Equalise));
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Vent));
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Vent));
  EXPECT_FALSE(hw->set_safety(0, SafeAction::Equalise));  // refused: joint 1 holds (its vent line off)
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.last_bits(), 0b1000'0000u);
}

TEST(ComediSafety, ADoSubdeviceNeedsNoDirectionAndHighLinesShareOneWrite) {
  SafetyRig rig;
  rig.cfg.dio_subdevice = 1;  // the 48-line DO
  rig.cfg.vent_channels = {33, 40};
  rig.cfg.equalise_channels = {47, 32};
  auto hw = rig.active();
  EXPECT_TRUE(rig.cards->dio_outputs.empty());
  const DioWrite& w = rig.cards->dio_writes.back();
  EXPECT_EQ(w.subdevice, 1u);
  EXPECT_EQ(w.base, 32u);
  EXPECT_EQ(w.mask, (1u << 1) | (1u << 8) | (1u << 15) | 1u);
  EXPECT_EQ(hw->dio_base(), 32u);
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Vent));
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Equalise));
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  EXPECT_EQ(rig.cards->lines, (std::uint64_t{1} << 40) | (std::uint64_t{1} << 47));
}

TEST(ComediSafety, TheLinesShareTheAnalogCardOrTheCounterCardNode) {
  SafetyRig rig;
  rig.cards->nodes["/dev/comedi0"].subdevices.push_back(dio_board().subdevices[1]);  // subdevice 2: DO
  rig.cfg.dio_device = "";                                                           // the AO card's node
  auto hw = rig.active();
  EXPECT_EQ(rig.cards->opened.size(), 1u);
  EXPECT_EQ(rig.cards->dio_writes.back().subdevice, 2u);
  SafetyRig rig2;
  rig2.cards->nodes["/dev/comedi0"] = pci1720(false);
  rig2.cfg.encoder_device = "/dev/comedi1";
  rig2.cards->nodes["/dev/comedi1"].subdevices.push_back(counter_board().subdevices[0]);
  auto hw2 = rig2.active();
  EXPECT_EQ(rig2.cards->opened.size(), 2u);  // the encoders' node, opened once for both
  EXPECT_EQ(rig2.cards->dio_writes.back().device, 1);
}

TEST(ComediSafety, TheSafeStateKeepsTheCommandedLines) {
  SafetyRig rig;
  auto hw = rig.active();
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Vent));
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Equalise));
  set_valves(*hw, 9.0, 1.0);
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  ASSERT_EQ(hw->deactivate(), CallbackReturn::Success);
  EXPECT_EQ(rig.last_bits(), 0b1001u);  // the safe command's write repeats the lines: still venting
  EXPECT_EQ(rig.cards->last_code(0), 2048);
  ASSERT_EQ(hw->activate(), CallbackReturn::Success);  // a new run starts closed
  EXPECT_EQ(rig.last_bits(), 0u);
  ASSERT_TRUE(hw->set_safety(1, SafeAction::Vent));
  ASSERT_EQ(hw->write(0.0, 0.01), ReturnType::Ok);
  const std::size_t before = rig.cards->dio_writes.size();
  EXPECT_EQ(hw->report_error(), CallbackReturn::Success);
  EXPECT_EQ(rig.cards->dio_writes.size(), before + 2);  // the safe command's write and on_error's
  EXPECT_EQ(rig.last_bits(), 0b0010u);
  SafetyRig rig2;
  auto hw2 = rig2.active();
  ASSERT_TRUE(hw2->set_safety(0, SafeAction::Vent));
  hw2.reset();  // destroyed while Active, the latched vent not yet written: written now
  EXPECT_EQ(rig2.last_bits(), 0b0001u);
  EXPECT_EQ(rig2.cards->last_code(0), 2048);
  EXPECT_TRUE(rig2.cards->closed[1]);
}

TEST(ComediSafety, AFailingDigitalWriteIsAnErrorAndTheValvesAreStillWritten) {
  SafetyRig rig;
  auto hw = rig.active();
  ASSERT_TRUE(hw->set_safety(0, SafeAction::Vent));
  rig.cards->fail_dio_writes = 1;
  set_valves(*hw, 6.0, 7.0);
  EXPECT_EQ(hw->write(0.0, 0.01), ReturnType::Error);
  EXPECT_NE(hw->trouble().find("digital-output write on channel 0 failed: Input/output error"), std::string::npos)
      << hw->trouble();
  EXPECT_EQ(rig.cards->last_code(1), 2867);
  EXPECT_EQ(hw->report_error(), CallbackReturn::Success);  // the next writes go through: vent
  EXPECT_EQ(rig.last_bits(), 0b0001u);
  SafetyRig dead;
  auto hw2 = dead.active();
  ASSERT_TRUE(hw2->set_safety(1, SafeAction::Vent));
  dead.cards->fail_dio_writes = 2;  // the safe command's and on_error's
  EXPECT_EQ(hw2->report_error(), CallbackReturn::Error);
  EXPECT_NE(hw2->trouble().find("digital-output write"), std::string::npos) << hw2->trouble();
  EXPECT_EQ(dead.cards->last_code(0), 2048);
  EXPECT_EQ(dead.cards->last_code(1), 2048);
}

TEST(ComediSafety, RefusesMissingOrUnfitDigitalOutputs) {
  SafetyRig rig;
  rig.cfg.dio_device = "";  // the PCI-1720's node: no digital subdevice
  std::string why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.dio_subdevice: '/dev/comedi0' has no digital-output or digital-I/O"),
            std::string::npos)
      << why;
  EXPECT_TRUE(rig.cards->dio_writes.empty());
  rig.cfg.dio_device = "/dev/comedi5";
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.dio_device: cannot open '/dev/comedi5'"), std::string::npos) << why;
  rig.cfg.dio_device = "/dev/comedi1";
  rig.cfg.dio_subdevice = 2;
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.dio_subdevice: subdevice 2 of '/dev/comedi1' is not a digital"),
            std::string::npos)
      << why;
  rig.cfg.dio_subdevice = -1;
  rig.cfg.vent_channels = {0, 24};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.vent_channels: joint 2 on channel 24, but digital subdevice 0 of "
                     "'/dev/comedi1' has 24 channels (0..23)"),
            std::string::npos)
      << why;
  rig.cfg.vent_channels = {0, 1};
  rig.cfg.equalise_channels = {2, 1};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.equalise_channels: joint 2 on channel 1, which is already in use"),
            std::string::npos)
      << why;
  rig.cfg.equalise_channels = {2, 2};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.equalise_channels: joint 2 on channel 2, which is already in use"),
            std::string::npos)
      << why;
  rig.cfg.equalise_channels = {2};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.equalise_channels: 1 line for a plant with 2 joints"), std::string::npos) << why;
  rig.cfg.equalise_channels = {2, 3};
  rig.cfg.dio_subdevice = 1;
  rig.cfg.vent_channels = {30, 33};
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.vent_channels: the safety lines span channels 2..33"), std::string::npos) << why;
  rig.cfg.dio_subdevice = -1;
  rig.cfg.vent_channels = {0, 1};
  rig.cards->fail_dio_config = true;
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.dio_subdevice: making channel 0 of subdevice 0 an output failed"),
            std::string::npos)
      << why;
  rig.cards->fail_dio_config = false;
  rig.cards->fail_dio_writes = 1;
  why = rig.refusal();
  EXPECT_NE(why.find("hardware.comedi.vent_channels: writing the safety outputs (hold: all off) failed"),
            std::string::npos)
      << why;
  for (bool c : rig.cards->closed) EXPECT_TRUE(c);
}

TEST(ComediSafety, ReadWriteAndSetSafetyAllocateNothingWithTheOutputsConfigured) {
  SafetyRig rig;
  rig.counting_cards();
  rig.cfg.dio_active_low = true;
  auto hw = rig.active();
  const SafeAction actions[] = {SafeAction::Hold, SafeAction::Vent, SafeAction::Equalise};
  std::size_t allocations = 0;
  {
    pamctl::testing::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      hw->commands()[0] = 5.0 + 4.0 * std::sin(0.01 * k);
      hw->commands()[1] = 12.0 - 0.02 * k;
      if (k % 100 == 0)
        for (std::size_t j = 0; j < 2; ++j) (void)hw->set_safety(j, actions[(k / 100 + j) % 3]);
      (void)hw->read(0.001 * k, 0.001);
      (void)hw->write(0.001 * k, 0.001);
    }
    (void)hw->set_safety(0, SafeAction::Vent);
    (void)hw->set_safety(1, SafeAction::Equalise);
    rig.cards->fail_dio_writes = 3;
    (void)hw->write(1.0, 0.001);
    (void)hw->report_error();
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_NE(hw->trouble().find("digital-output write"), std::string::npos) << hw->trouble();
  EXPECT_EQ(rig.cards->dio_writes.size(), 2u + 1000u);  // configure, activate, one per write (the failed ones not)
  EXPECT_EQ(hw->safety_bits(), 0b1001u);
}

// ---- the loop ---------------------------------------------------------------------------------

TEST(Comedi, RtLoopDrivesTheFakeAndEndsInTheSafeState) {
  Rig rig;
  rig.loop_scenario();
  rig.cards->follow_valves = true;
  auto hw = rig.make();
  const RtResult r = rig.run_loop(*hw);
  EXPECT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_GT(r.steps, 10u);
  EXPECT_GE(rig.cards->reads, 2 * (r.steps - 1));  // both encoders, every cycle
  EXPECT_GT(rig.cards->writes_on(0), r.steps);     // configure + activate + the cycles + the stop
  EXPECT_EQ(hw->lifecycle(), Lifecycle::Inactive);
  EXPECT_EQ(rig.cards->last_code(0), 2048);
  EXPECT_EQ(rig.cards->last_code(1), 2048);
  bool moved = false;  // the controller's commands reached the card
  for (const auto& w : rig.cards->writes) moved = moved || w.raw != 2048;
  EXPECT_TRUE(moved);
}

TEST(Comedi, RtLoopStopsOnAFailingCounterAndReportsTheError) {
  Rig rig;
  rig.loop_scenario();
  auto hw = rig.make();
  rig.cards->fail_reads = true;
  const RtResult r = rig.run_loop(*hw);
  EXPECT_EQ(r.stop, RtStop::HardwareError);
  EXPECT_EQ(hw->lifecycle(), Lifecycle::Error);
  EXPECT_EQ(rig.cards->last_code(0), 2048);
  EXPECT_EQ(rig.cards->last_code(1), 2048);
}

// The loop's cycle allocates nothing with the safety outputs configured, through a safe state
// that vents (the limit checks trip on an encoder jump: set_safety on both joints, the lines
// written), counted from sample 10 to the stop.
TEST(ComediSafety, RtLoopCycleAllocatesNothingThroughAVentingSafeState) {
  SafetyRig rig;
  rig.vent_on_an_encoder_jump();
  rig.cards->script[1];
  CountingComediHardware hw(*rig.plant, rig.s.simulation, rig.cfg, std::make_unique<FakeComediLink>(rig.cards));
  const RtResult r = rig.run_loop(hw);
  EXPECT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  ASSERT_TRUE(r.safe_state);
  ASSERT_TRUE(hw.counted);
  EXPECT_EQ(hw.allocations, 0u);
  EXPECT_EQ(rig.cards->lines, 0b0011u);
}

// The limit checks trip (joint 1's encoder jumps 20000 counts, 8.7 rad, between two samples) with
// supervisor.safe_action vent: the loop latches vent on both joints in the sample the safe state
// starts and the same cycle's write sends it; the lines stay vented to the end, nothing is
// refused and nothing warned. The same run without the keys holds and warns (as before).
TEST(ComediSafety, RtLoopVentsThroughTheDigitalOutputsWhenTheLimitChecksTrip) {
  const auto run = [](SafetyRig& rig) {
    rig.vent_on_an_encoder_jump();
    auto hw = rig.make();
    return rig.run_loop(*hw);
  };
  const auto warned = [](const RtResult& r) {
    bool w = false;
    for (const auto& x : r.timing.warnings) w = w || x.find("safe action 'vent' is not available") == 0;
    return w;
  };
  SafetyRig rig;
  const RtResult r = run(rig);
  EXPECT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  ASSERT_TRUE(r.safe_state);
  EXPECT_NEAR(r.safe_state_time, 0.05, 1e-9);  // the 51st reading (sample 50)
  EXPECT_NE(r.fault_reason.find("safe action: vent"), std::string::npos) << r.fault_reason;
  EXPECT_EQ(r.fault_reason.find("not available"), std::string::npos) << r.fault_reason;
  EXPECT_FALSE(warned(r));
  const auto& w = rig.cards->dio_writes;
  ASSERT_GT(w.size(), r.steps);  // configure, activate, every cycle, the stop
  std::size_t first_vent = w.size();
  for (std::size_t i = 0; i < w.size() && first_vent == w.size(); ++i)
    if (w[i].bits != 0) first_vent = i;
  ASSERT_LT(first_vent, w.size());
  EXPECT_EQ(first_vent, 2u + 50u);  // configure, activate, samples 0..49 held; sample 50's write vents
  for (std::size_t i = first_vent; i < w.size(); ++i) EXPECT_EQ(w[i].bits, 0b0011u) << "write " << i;
  EXPECT_EQ(rig.cards->lines, 0b0011u);  // left venting after the run
  EXPECT_EQ(rig.cards->last_code(0), 2048);
  EXPECT_EQ(rig.cards->last_code(1), 2048);

  SafetyRig bare;  // no safety outputs
  bare.cfg.vent_channels.clear();
  bare.cfg.equalise_channels.clear();
  const RtResult h = run(bare);
  ASSERT_TRUE(h.safe_state);
  EXPECT_EQ(h.safe_state_time, r.safe_state_time);
  EXPECT_NE(h.fault_reason.find("(not available here: held instead)"), std::string::npos) << h.fault_reason;
  EXPECT_TRUE(warned(h));
  EXPECT_TRUE(bare.cards->dio_writes.empty());
}

// ---- the scenario's hardware.comedi section -----------------------------------------------------

TEST(ComediScenario, SectionIsReadWithDefaultsAndRecorded) {
  const Scenario s = rig_scenario(
      "hardware:\n  comedi:\n    device: /dev/comedi2\n    ao_channels: [2, 3]\n    counter_channels: [1, 0]\n"
      "    counts_per_rev: 4000\n    sign: [-1, 1]\n    zero_offset: [0.5, -0.25]\n    counter_bits: 24\n"
      "    volt_limits: [0.5, 9.5]\n    safe_volts: 5.1\n");
  const ComediConfig& c = s.hardware.comedi;
  EXPECT_TRUE(s.hardware.given);
  EXPECT_EQ(c.device, "/dev/comedi2");
  EXPECT_EQ(c.encoder_device, "/dev/comedi2");  // default: the AO device
  EXPECT_EQ(c.ao_subdevice, -1);
  EXPECT_EQ(c.ao_range, -1);
  EXPECT_EQ(c.ao_channels, (std::vector<int>{2, 3}));
  EXPECT_EQ(c.counter_channels, (std::vector<int>{1, 0}));
  EXPECT_EQ(c.counts_per_rev, 4000);
  EXPECT_EQ(c.sign, (std::vector<int>{-1, 1}));
  EXPECT_EQ(c.zero_offset, (std::vector<double>{0.5, -0.25}));
  EXPECT_EQ(c.counter_bits, 24);
  EXPECT_EQ(c.volt_min, 0.5);
  EXPECT_EQ(c.volt_max, 9.5);
  EXPECT_EQ(c.safe_volts, 5.1);
  EXPECT_NE(s.effective_yaml.find("counts_per_rev: 4000"), std::string::npos) << s.effective_yaml;
  EXPECT_NE(s.effective_yaml.find("encoder_device: /dev/comedi2"), std::string::npos) << s.effective_yaml;
  // Reloads to the same config.
  const Scenario again = parse_scenario(s.effective_yaml, "config.yaml");
  EXPECT_EQ(again.hardware.comedi.counter_channels, c.counter_channels);
  EXPECT_EQ(again.hardware.comedi.zero_offset, c.zero_offset);
}

TEST(ComediScenario, EmptySectionGivesTheDefaultsAndNoSectionEmitsNothing) {
  const Scenario s = rig_scenario("hardware: {comedi: {}}\n");
  const ComediConfig& c = s.hardware.comedi;
  EXPECT_EQ(c.device, "/dev/comedi0");
  EXPECT_EQ(c.ao_channels, (std::vector<int>{0, 1}));
  EXPECT_EQ(c.counter_channels, (std::vector<int>{0, 1}));
  EXPECT_EQ(c.counts_per_rev, 14400);
  EXPECT_EQ(c.counter_bits, 32);
  EXPECT_EQ(c.safe_volts, 5.0);
  EXPECT_NE(s.effective_yaml.find("comedi"), std::string::npos);
  EXPECT_EQ(rig_scenario().effective_yaml.find("comedi"), std::string::npos);
  EXPECT_EQ(rig_scenario("hardware: {udp: {}}\n").effective_yaml.find("comedi"), std::string::npos);
}

TEST(ComediScenario, SafetyOutputKeysAreReadAndRecordedOnlyWhenGiven) {
  const Scenario s = rig_scenario(
      "hardware:\n  comedi:\n    vent_channels: [4, 5]\n    equalise_channels: [6, 7]\n    dio_device: /dev/comedi1\n"
      "    dio_subdevice: 2\n    dio_active_low: true\n");
  const ComediConfig& c = s.hardware.comedi;
  EXPECT_EQ(c.vent_channels, (std::vector<int>{4, 5}));
  EXPECT_EQ(c.equalise_channels, (std::vector<int>{6, 7}));
  EXPECT_EQ(c.dio_node(), "/dev/comedi1");
  EXPECT_EQ(c.dio_subdevice, 2);
  EXPECT_TRUE(c.dio_active_low);
  const Scenario again = parse_scenario(s.effective_yaml, "config.yaml");
  EXPECT_EQ(again.hardware.comedi.vent_channels, c.vent_channels);
  EXPECT_EQ(again.hardware.comedi.equalise_channels, c.equalise_channels);
  EXPECT_TRUE(again.hardware.comedi.dio_active_low);
  // Vent only: the other digital keys get their defaults, and are recorded.
  const Scenario v = rig_scenario("hardware: {comedi: {vent_channels: [0, 1]}}\n");
  EXPECT_TRUE(v.hardware.comedi.equalise_channels.empty());
  EXPECT_EQ(v.hardware.comedi.dio_node(), "/dev/comedi0");
  EXPECT_FALSE(v.hardware.comedi.dio_active_low);
  EXPECT_NE(v.effective_yaml.find("dio_active_low: false"), std::string::npos) << v.effective_yaml;
  EXPECT_EQ(v.effective_yaml.find("equalise_channels"), std::string::npos) << v.effective_yaml;
  // Without them: no safety outputs, and config.yaml as before (none of the keys).
  const Scenario none = rig_scenario("hardware: {comedi: {}}\n");
  EXPECT_FALSE(none.hardware.comedi.has_safety_outputs());
  for (const char* k : {"vent_channels", "equalise_channels", "dio_device", "dio_subdevice", "dio_active_low"})
    EXPECT_EQ(none.effective_yaml.find(k), std::string::npos) << k << " in " << none.effective_yaml;
}

TEST(ComediScenario, OneJointListsSizeTheOtherDefaults) {
  const Scenario s = rig_scenario("hardware: {comedi: {ao_channels: [2]}}\n");
  EXPECT_EQ(s.hardware.comedi.counter_channels, (std::vector<int>{0}));
  EXPECT_EQ(s.hardware.comedi.sign, (std::vector<int>{1}));
  EXPECT_EQ(s.hardware.comedi.zero_offset, (std::vector<double>{0.0}));
}

TEST(ComediScenario, BadKeysAndValuesAreNamed) {
  using pamctl::test::scenario_error;
  const auto err = [](const std::string& comedi) {
    return scenario_error("plant: {type: pam-rig}\nhardware:\n  comedi: " + comedi + "\n");
  };
  struct Case {
    std::string comedi, want1, want2;
  };
  const std::vector<Case> cases{
      {"{countsperrev: 100}", "countsperrev", "counts_per_rev"},
      {"{counter_bits: 40}", "key 'hardware.comedi.counter_bits'", "[2, 32]"},
      {"{counter_bits: 1}", "key 'hardware.comedi.counter_bits'", "[2, 32]"},
      {"{counts_per_rev: 0}", "key 'hardware.comedi.counts_per_rev'", "integer"},
      {"{sign: [1, 0]}", "key 'hardware.comedi.sign'", "1 or -1"},
      {"{sign: [1, 2]}", "key 'hardware.comedi.sign'", "entry 2"},
      {"{volt_limits: [0, 12]}", "key 'hardware.comedi.volt_limits'", "[0, 10]"},
      {"{volt_limits: [6, 4]}", "key 'hardware.comedi.volt_limits'", "min < max"},
      {"{safe_volts: 11}", "key 'hardware.comedi.safe_volts'", "[0, 10]"},
      {"{volt_limits: [1, 4], safe_volts: 5}", "key 'hardware.comedi.safe_volts'", "[1, 4]"},
      {"{volt_limits: [6, 9]}", "key 'hardware.comedi.safe_volts'", "the default 5 V"},
      {"{ao_channels: [0, 0]}", "key 'hardware.comedi.ao_channels'", "given twice"},
      {"{ao_channels: [0.5, 1]}", "key 'hardware.comedi.ao_channels'", "integer"},
      {"{ao_channels: [0, 300]}", "key 'hardware.comedi.ao_channels'", "[0, 255]"},
      {"{ao_channels: []}", "key 'hardware.comedi.ao_channels'", "non-empty"},
      {"{counter_channels: [0]}", "key 'hardware.comedi.counter_channels'", "2 numbers"},
      {"{zero_offset: [0, 1, 2]}", "key 'hardware.comedi.zero_offset'", "2 numbers"},
      {"{ao_subdevice: -2}", "key 'hardware.comedi.ao_subdevice'", "[-1, 255]"},
      {"{ao_range: 1.5}", "key 'hardware.comedi.ao_range'", "integer"},
      {"{counter_subdevice: x}", "key 'hardware.comedi.counter_subdevice'", "integer"},
      {"{device: ''}", "key 'hardware.comedi.device'", "device node"},
      {"{encoder_device: ''}", "key 'hardware.comedi.encoder_device'", "device node"},
      {"{vent_channels: [0]}", "key 'hardware.comedi.vent_channels'", "2 numbers"},
      {"{vent_channels: [0, 0]}", "key 'hardware.comedi.vent_channels'", "given twice"},
      {"{vent_channels: [0, 256]}", "key 'hardware.comedi.vent_channels'", "[0, 255]"},
      {"{vent_channels: [0, 1.5]}", "key 'hardware.comedi.vent_channels'", "integer"},
      {"{equalise_channels: [2, 3, 4]}", "key 'hardware.comedi.equalise_channels'", "2 numbers"},
      {"{vent_channels: [0, 1], equalise_channels: [2, 0]}", "key 'hardware.comedi.equalise_channels'",
       "also joint 1's vent channel"},
      {"{dio_subdevice: 3}", "key 'hardware.comedi.dio_subdevice'", "needs vent_channels or equalise_channels"},
      {"{dio_active_low: true}", "key 'hardware.comedi.dio_active_low'", "needs vent_channels"},
      {"{dio_device: /dev/comedi1}", "key 'hardware.comedi.dio_device'", "needs vent_channels"},
      {"{vent_channels: [0, 1], dio_subdevice: -2}", "key 'hardware.comedi.dio_subdevice'", "[-1, 255]"},
      {"{vent_channels: [0, 1], dio_active_low: 2}", "key 'hardware.comedi.dio_active_low'", "true or false"},
      {"{vent_channels: [0, 1], dio_device: ''}", "key 'hardware.comedi.dio_device'", "device node"},
      {"{vent_channel: [0, 1]}", "vent_channel", "vent_channels"},
  };
  for (const auto& c : cases) {
    const std::string e = err(c.comedi);
    EXPECT_NE(e.find(c.want1), std::string::npos) << c.comedi << " → " << e;
    EXPECT_NE(e.find(c.want2), std::string::npos) << c.comedi << " → " << e;
    EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << c.comedi << " → " << e;
  }
}

TEST(ComediScenario, TheSeedFileLoads) {
  const Scenario s = load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/fuzz/seeds/scenario/hardware-comedi.yaml");
  EXPECT_TRUE(s.hardware.given);
  EXPECT_EQ(s.hardware.comedi.encoder_device, "/dev/comedi1");
  EXPECT_EQ(s.hardware.comedi.sign, (std::vector<int>{1, -1}));
}
