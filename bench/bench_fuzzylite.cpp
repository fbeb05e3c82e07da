// The EAFSMC fuzzy system (paper eq 27–30, 46) in pamctl and in fuzzylite 6.0, in the same binary:
//   ξ over the 7×7 grid of eq-46 MFs on (s1, s2), the 6 grid outputs F̂1, F̂2, b̂11, b̂12, b̂21, b̂22
//   = Θᵀξ, the 2 single-input outputs ĥ_j = θ_hjᵀ ξ_j(s_j) over 7 MFs, and (Update) the consequent
//   adaptation Θ += ξ gᵀ, θ_hj += c_j ξ_j.
//   pamctl   : GridBasis::eval + Eigen Θᵀξ + ĥ from the grid's normalised memberships (as
//              eafsmc.cpp does when the single-input partition equals the grid's) + Eigen rank-1.
//   fuzzylite: one fl::Engine, inputs s1, s2, outputs F1 F2 b11 b12 b21 b22 h1 h2, 49 grid rules
//              "if s1 is A and s2 is B then F1 is R_l and … and b22 is R_l" plus 2 × 7 rules
//              "if s_j is A then h_j is H_a" (fl::Constant consequents, AlgebraicProduct,
//              WeightedAverage TakagiSugeno), evaluated with engine.process(); the adaptation reads
//              ξ from the rules' activation degrees and writes the 49·6 + 2·7 new consequents into
//              the fl::Constant terms with setValue(), which is how a fuzzylite user adapts a TS system.
// Both start from the same Θ; the setup checks (SkipWithError) that both give the same 8 outputs to
// 1e-9 at a few points, before and after one update. Each fuzzylite benchmark also times the
// matching pamctl kernel right after its own loop (same iteration count, same points) and reports
// the counter "fl_over_pamctl" = fuzzylite time / pamctl time per iteration (thread CPU time) and
// "pamctl_ns" = that pamctl time per iteration.
// Run: build/bench/pamctl_bench --benchmark_filter=EafsmcFuzzy
#include <benchmark/benchmark.h>
#include <fl/Headers.h>
#include <time.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "support/fuzzylite_bridge.hpp"

using namespace pamctl::fuzzy;

namespace {

constexpr int kM = 2;               // joints = grid inputs
constexpr int kK = 7;               // MFs per input (eq 46)
constexpr int kR = kK * kK;         // grid rules
constexpr int kP = kM + kM * kM;    // grid outputs: F1 F2 b11 b12 b21 b22
constexpr double kGainRate = 1e-4;  // rank-1 gains g_c = kGainRate (c + 1) s_{c mod 2}
constexpr double kHRate = 1e-4;     // θ_hj += kHRate s_j ξ_j
const char* const kOutNames[kP + kM] = {"F1", "F2", "b11", "b12", "b21", "b22", "h1", "h2"};

/// The surface values visited: s(k) = (0.8 sin(0.001 k), 0.6 cos(0.0013 k)).
inline std::array<double, kM> surface(std::size_t k) {
  const double t = static_cast<double>(k);
  return {0.8 * std::sin(1e-3 * t), 0.6 * std::cos(1.3e-3 * t)};
}

/// Deterministic initial consequents shared by both implementations: F̂ columns in [−5, 5], the b̂
/// columns around B0 = diag(1, 2) (as the controller starts), θ_h in [−1, 1].
struct InitialTheta {
  Eigen::MatrixXd grid = Eigen::MatrixXd::Zero(kR, kP);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(kK, kM);
  InitialTheta() {
    std::mt19937_64 rng(46);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double b0[kM * kM] = {1.0, 0.0, 0.0, 2.0};
    for (int l = 0; l < kR; ++l) {
      for (int c = 0; c < kM; ++c) grid(l, c) = 5.0 * u(rng);
      for (int c = 0; c < kM * kM; ++c) grid(l, kM + c) = b0[c] + 0.1 * u(rng);
    }
    for (int a = 0; a < kK; ++a)
      for (int j = 0; j < kM; ++j) h(a, j) = u(rng);
  }
};

/// pamctl's kernel, the same operations as Eafsmc::update's fuzzy part (dense, shared partition).
struct PamctlFuzzy {
  GridBasis grid{std::vector<InputPartition>(kM, paper_eq46_partition())};
  GridWorkspace ws = grid.make_workspace();
  Eigen::MatrixXd theta, theta_h;
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(kR), est = Eigen::VectorXd::Zero(kP), gain = Eigen::VectorXd::Zero(kP);
  Eigen::MatrixXd xis = Eigen::MatrixXd::Zero(kK, kM);
  std::array<double, kM> h{};

  explicit PamctlFuzzy(const InitialTheta& t0) : theta(t0.grid), theta_h(t0.h) {}

  /// ξ(s), est = Θᵀξ, ĥ_j. Returns the total firing (0 = nothing fired).
  double eval(const std::array<double, kM>& s) {
    const double fired = grid.eval(std::span<const double>(s.data(), kM), std::span<double>(xi.data(), kR), ws);
    for (int j = 0; j < kM; ++j) {
      const auto mu = grid.normalized_memberships(ws, static_cast<std::size_t>(j));
      for (int a = 0; a < kK; ++a) xis(a, j) = mu[static_cast<std::size_t>(a)];
    }
    est.noalias() = theta.transpose() * xi;
    for (int j = 0; j < kM; ++j) h[static_cast<std::size_t>(j)] = theta_h.col(j).dot(xis.col(j));
    return fired;
  }
  /// Θ += ξ gᵀ and θ_hj += kHRate s_j ξ_j with the ξ of the last eval.
  void update(const std::array<double, kM>& s) {
    for (int c = 0; c < kP; ++c) gain[c] = kGainRate * (c + 1) * s[static_cast<std::size_t>(c % kM)];
    theta.noalias() += xi * gain.transpose();
    for (int j = 0; j < kM; ++j) theta_h.col(j) += (kHRate * s[static_cast<std::size_t>(j)]) * xis.col(j);
  }
  [[nodiscard]] double output(int o) const { return o < kP ? est[o] : h[static_cast<std::size_t>(o - kP)]; }
};

using pamctl::test_support::MachEpsGuard;
using pamctl::test_support::to_fuzzylite;

/// The same system as one fuzzylite Takagi–Sugeno engine.
struct FuzzyliteFuzzy {
  std::unique_ptr<fl::Engine> engine = std::make_unique<fl::Engine>("eafsmc");
  std::array<fl::InputVariable*, kM> in{};
  std::array<fl::OutputVariable*, kP + kM> out{};
  std::vector<fl::Constant*> grid_terms;  ///< [l · kP + c]: consequent of rule l for output c
  std::vector<fl::Constant*> h_terms;     ///< [j · kK + a]: consequent of ĥ_j's rule a
  std::vector<fl::Rule*> grid_rules;      ///< 49
  std::vector<fl::Rule*> h_rules;         ///< [j · kK + a]
  std::vector<double> xi = std::vector<double>(kR), xis = std::vector<double>(kM * kK);
  std::array<double, kP> gain{};
  bool ok = true;

  explicit FuzzyliteFuzzy(const InitialTheta& t0) {
    const InputPartition p = paper_eq46_partition();
    for (int i = 0; i < kM; ++i) {
      auto* v = new fl::InputVariable("s" + std::to_string(i + 1), -1e6, 1e6);
      v->setLockValueInRange(false);
      for (const auto& mf : p.mfs()) {
        fl::Term* t = to_fuzzylite(mf);
        ok = ok && t != nullptr;
        if (t) v->addTerm(t);
      }
      engine->addInputVariable(v);
      in[static_cast<std::size_t>(i)] = v;
    }
    for (int o = 0; o < kP + kM; ++o) {
      auto* v = new fl::OutputVariable(kOutNames[o], -1e6, 1e6);
      v->setLockValueInRange(false);
      v->setLockPreviousValue(false);
      v->setDefaultValue(fl::nan);
      v->setAggregation(fl::null);
      v->setDefuzzifier(new fl::WeightedAverage(fl::WeightedAverage::TakagiSugeno));
      engine->addOutputVariable(v);
      out[static_cast<std::size_t>(o)] = v;
    }
    for (int l = 0; l < kR; ++l)
      for (int c = 0; c < kP; ++c) {
        auto* t = new fl::Constant("R" + std::to_string(l), t0.grid(l, c));
        out[static_cast<std::size_t>(c)]->addTerm(t);
        grid_terms.push_back(t);
      }
    for (int j = 0; j < kM; ++j)
      for (int a = 0; a < kK; ++a) {
        auto* t = new fl::Constant("H" + std::to_string(a), t0.h(a, j));
        out[static_cast<std::size_t>(kP + j)]->addTerm(t);
        h_terms.push_back(t);
      }
    auto* rules = new fl::RuleBlock("eafsmc");
    rules->setConjunction(new fl::AlgebraicProduct);
    rules->setDisjunction(fl::null);
    rules->setImplication(fl::null);  // Takagi–Sugeno: the weighted average uses the firing degrees
    rules->setActivation(new fl::General);
    engine->addRuleBlock(rules);
    for (int l = 0; l < kR; ++l) {
      const auto& a0 = p.mfs()[static_cast<std::size_t>(l / kK)].name;
      const auto& a1 = p.mfs()[static_cast<std::size_t>(l % kK)].name;
      std::string text = "if s1 is " + a0 + " and s2 is " + a1 + " then";
      for (int c = 0; c < kP; ++c) text += std::string(c ? " and " : " ") + kOutNames[c] + " is R" + std::to_string(l);
      fl::Rule* r = fl::Rule::parse(text, engine.get());
      rules->addRule(r);
      grid_rules.push_back(r);
    }
    for (int j = 0; j < kM; ++j)
      for (int a = 0; a < kK; ++a) {
        const std::string text = "if s" + std::to_string(j + 1) + " is " + p.mfs()[static_cast<std::size_t>(a)].name +
                                 " then " + kOutNames[kP + j] + " is H" + std::to_string(a);
        fl::Rule* r = fl::Rule::parse(text, engine.get());
        rules->addRule(r);
        h_rules.push_back(r);
      }
    std::string status;
    ok = ok && engine->isReady(&status);
  }

  void eval(const std::array<double, kM>& s) {
    for (int i = 0; i < kM; ++i) in[static_cast<std::size_t>(i)]->setValue(s[static_cast<std::size_t>(i)]);
    engine->process();
  }
  [[nodiscard]] double output(int o) const { return out[static_cast<std::size_t>(o)]->getValue(); }

  /// The adaptation a fuzzylite user writes: ξ from the rules' activation degrees of the last
  /// process(), then every consequent constant rewritten with setValue().
  void update(const std::array<double, kM>& s) {
    double sum = 0.0;
    for (int l = 0; l < kR; ++l)
      sum += (xi[static_cast<std::size_t>(l)] = grid_rules[static_cast<std::size_t>(l)]->getActivationDegree());
    for (double& v : xi) v /= sum;
    for (int j = 0; j < kM; ++j) {
      double sj = 0.0;
      for (int a = 0; a < kK; ++a) {
        const auto q = static_cast<std::size_t>(j * kK + a);
        sj += (xis[q] = h_rules[q]->getActivationDegree());
      }
      for (int a = 0; a < kK; ++a) xis[static_cast<std::size_t>(j * kK + a)] /= sj;
    }
    for (int c = 0; c < kP; ++c)
      gain[static_cast<std::size_t>(c)] = kGainRate * (c + 1) * s[static_cast<std::size_t>(c % kM)];
    for (int l = 0; l < kR; ++l)
      for (int c = 0; c < kP; ++c) {
        fl::Constant* t = grid_terms[static_cast<std::size_t>(l * kP + c)];
        t->setValue(t->getValue() + xi[static_cast<std::size_t>(l)] * gain[static_cast<std::size_t>(c)]);
      }
    for (int j = 0; j < kM; ++j)
      for (int a = 0; a < kK; ++a) {
        const auto q = static_cast<std::size_t>(j * kK + a);
        h_terms[q]->setValue(h_terms[q]->getValue() + kHRate * s[static_cast<std::size_t>(j)] * xis[q]);
      }
  }
};

/// Both implementations, checked against each other before the timed loop: the 8 outputs at a few
/// surface values, then after one update on each, at the next value. Returns the worst difference
/// (or +inf when an engine was not ready / an output missing).
double max_difference(PamctlFuzzy& pc, FuzzyliteFuzzy& fz) {
  if (!fz.ok) return INFINITY;
  double worst = 0.0;
  auto compare = [&](const std::array<double, kM>& s) {
    if (!(pc.eval(s) > 0.0)) worst = INFINITY;
    fz.eval(s);
    for (int o = 0; o < kP + kM; ++o) {
      const double d = std::abs(pc.output(o) - fz.output(o));
      if (!(d <= worst)) worst = std::isfinite(d) ? d : INFINITY;  // NaN counts as a mismatch
    }
  };
  for (std::size_t k : {0u, 777u, 2500u, 4100u, 5900u}) compare(surface(k));
  compare(surface(0));
  pc.update(surface(0));
  fz.update(surface(0));
  compare(surface(1));
  return worst;
}

enum class Work { Eval, EvalUpdate };

/// CPU time of the calling thread (the ratio is taken on CPU time, like the benchmarks' "CPU"
/// column, so that other processes on a loaded machine distort it less than wall time would).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

inline double pamctl_iteration(PamctlFuzzy& pc, std::size_t k, Work w) {
  const auto s = surface(k);
  benchmark::DoNotOptimize(s.data());
  pc.eval(s);
  if (w == Work::EvalUpdate) pc.update(s);
  return pc.est[0] + pc.h[0];
}

inline double fuzzylite_iteration(FuzzyliteFuzzy& fz, std::size_t k, Work w) {
  const auto s = surface(k);
  benchmark::DoNotOptimize(s.data());
  fz.eval(s);
  if (w == Work::EvalUpdate) fz.update(s);
  return fz.output(0) + fz.output(kP);
}

void run_pamctl(benchmark::State& state, Work w) {
  const InitialTheta t0;
  PamctlFuzzy pc(t0);
  {
    const MachEpsGuard eps(0.0);
    PamctlFuzzy pc_check(t0);
    FuzzyliteFuzzy fz(t0);
    const double d = max_difference(pc_check, fz);
    if (!(d <= 1e-9)) {
      state.SkipWithError(("pamctl and fuzzylite differ by " + std::to_string(d)).c_str());
      return;
    }
    state.counters["max_abs_diff"] = d;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pamctl_iteration(pc, k++, w));
    benchmark::ClobberMemory();
  }
  state.counters["rules"] = kR + kM * kK;
}

void run_fuzzylite(benchmark::State& state, Work w) {
  const MachEpsGuard eps(0.0);
  const InitialTheta t0;
  FuzzyliteFuzzy fz(t0);
  {
    PamctlFuzzy pc_check(t0);
    FuzzyliteFuzzy fz_check(t0);
    const double d = max_difference(pc_check, fz_check);
    if (!(d <= 1e-9)) {
      state.SkipWithError(("pamctl and fuzzylite differ by " + std::to_string(d)).c_str());
      return;
    }
    state.counters["max_abs_diff"] = d;
  }
  std::size_t k = 0;
  const double t_fl0 = thread_cpu_seconds();
  for (auto _ : state) {
    benchmark::DoNotOptimize(fuzzylite_iteration(fz, k++, w));
    benchmark::ClobberMemory();
  }
  const double fl_s = thread_cpu_seconds() - t_fl0;
  // The matching pamctl kernel over the same points, same count, timed the same way (not part of
  // this benchmark's reported time), for the ratio.
  PamctlFuzzy pc(t0);
  const std::size_t n = k;
  const double t_pc0 = thread_cpu_seconds();
  for (std::size_t i = 0; i < n; ++i) {
    benchmark::DoNotOptimize(pamctl_iteration(pc, i, w));
    benchmark::ClobberMemory();
  }
  const double pc_s = thread_cpu_seconds() - t_pc0;
  state.counters["rules"] = kR + kM * kK;
  state.counters["pamctl_ns"] = n > 0 ? 1e9 * pc_s / static_cast<double>(n) : 0.0;
  state.counters["fl_over_pamctl"] = pc_s > 0.0 ? fl_s / pc_s : 0.0;
}

}  // namespace

static void BM_EafsmcFuzzyPamctl(benchmark::State& s) { run_pamctl(s, Work::EvalUpdate); }
static void BM_EafsmcFuzzyFuzzylite(benchmark::State& s) { run_fuzzylite(s, Work::EvalUpdate); }
static void BM_EafsmcFuzzyPamctl_EvalOnly(benchmark::State& s) { run_pamctl(s, Work::Eval); }
static void BM_EafsmcFuzzyFuzzylite_EvalOnly(benchmark::State& s) { run_fuzzylite(s, Work::Eval); }
BENCHMARK(BM_EafsmcFuzzyPamctl);
BENCHMARK(BM_EafsmcFuzzyFuzzylite);
BENCHMARK(BM_EafsmcFuzzyPamctl_EvalOnly);
BENCHMARK(BM_EafsmcFuzzyFuzzylite_EvalOnly);
