// Fuzzy basis evaluation cost (GridBasis::eval). Run: build/bench/pamctl_bench --benchmark_filter=Fuzzy
#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"

using namespace pamctl::fuzzy;

namespace {

/// Evaluates ξ at points that drift through [-1.5, 1.5) per input (a different point every
/// iteration, all inputs distinct), so nothing can be hoisted out of the loop.
void run_grid(benchmark::State& state, const GridBasis& basis) {
  GridWorkspace ws = basis.make_workspace();
  std::vector<double> xi(basis.rule_count());
  std::vector<double> x(basis.inputs());
  std::size_t n = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] = -1.5 + 3e-3 * static_cast<double>((n + 337 * i) % 1000) + 1e-7 * static_cast<double>(i);
    ++n;
    benchmark::DoNotOptimize(x.data());
    const double total = basis.eval(x, xi, ws);
    benchmark::DoNotOptimize(total);
    benchmark::DoNotOptimize(xi.data());
    benchmark::ClobberMemory();
  }
  state.counters["rules"] = static_cast<double>(basis.rule_count());
}

}  // namespace

static void BM_FuzzyGridBasis_1x7(benchmark::State& state) { run_grid(state, GridBasis({paper_eq46_partition()})); }
BENCHMARK(BM_FuzzyGridBasis_1x7);

static void BM_FuzzyGridBasis_7x7(benchmark::State& state) {
  run_grid(state, GridBasis({paper_eq46_partition(), paper_eq46_partition()}));
}
BENCHMARK(BM_FuzzyGridBasis_7x7);

static void BM_FuzzyGridBasis_7x7x7(benchmark::State& state) {
  run_grid(state, GridBasis({paper_eq46_partition(), paper_eq46_partition(), paper_eq46_partition()}));
}
BENCHMARK(BM_FuzzyGridBasis_7x7x7);
