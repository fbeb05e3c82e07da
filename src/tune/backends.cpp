/// @file backends.cpp
/// The optimiser backends of `pamctl tune` (backends.hpp), one row each: adding a backend is its
/// own file (tune_internal.hpp's seam) and one row here.

#include "pamctl/tune/backends.hpp"

#include <algorithm>
#include <iterator>

#include "pamctl/error.hpp"
#include "tune_internal.hpp"

namespace pamctl::tune {

namespace {

// The backends, one row each.
struct Backend {
  const char* name;
  const char* what;
  std::string (*run)(const std::string& algorithm, const detail::Problem& p);
};
const Backend kBackends[] = {
    {"nlopt:LN_BOBYQA", "NLopt BOBYQA: local, quadratic models (constraints through AUGLAG)", detail::run_nlopt},
    {"nlopt:LN_SBPLX", "NLopt Subplex: local, Nelder-Mead on subspaces (constraints through AUGLAG)",
     detail::run_nlopt},
    {"nlopt:LN_COBYLA", "NLopt COBYLA: local, linear models, constraints native", detail::run_nlopt},
    {"nlopt:GN_CRS2_LM", "NLopt CRS2 with local mutation: global (constraints through AUGLAG)", detail::run_nlopt},
    {"nlopt:GN_ISRES", "NLopt ISRES: global evolution strategy, constraints native", detail::run_nlopt},
    {"cmaes",
     "pamctl's CMA-ES (Hansen's tutorial): global, a generation per batch, the default CMA-ES (Kuri's death penalty)",
     detail::run_cmaes},
    {"pagmo:cmaes", "pagmo2 CMA-ES: global, offspring one at a time (Kuri's death penalty)", detail::run_pagmo},
    {"pagmo:pso", "pagmo2 generational PSO: global, a generation per batch (Kuri's death penalty)", detail::run_pagmo},
};

}  // namespace

std::vector<std::pair<std::string, std::string>> algorithms() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& b : kBackends) out.emplace_back(b.name, b.what);
  return out;
}

namespace detail {

std::string run_backend(const std::string& algorithm, const Problem& p) {
  const auto colon = algorithm.find(':');
  const std::string a = colon == std::string::npos ? algorithm : algorithm.substr(colon + 1);
  const auto* be =
      std::find_if(std::begin(kBackends), std::end(kBackends), [&](const Backend& b) { return algorithm == b.name; });
  if (be == std::end(kBackends)) throw InputError("unknown algorithm " + algorithm);
  return be->run(a, p);
}

}  // namespace detail

}  // namespace pamctl::tune
