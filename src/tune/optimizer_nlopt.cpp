/// @file optimizer_nlopt.cpp
/// NLopt backend of `pamctl tune` (Debian libnlopt-cxx-dev): local LN_SBPLX, LN_BOBYQA, LN_COBYLA
/// and global GN_CRS2_LM, GN_ISRES on the unit cube. COBYLA and ISRES take the constraints
/// natively; the others, when there are constraints, run inside NLopt's augmented Lagrangian
/// (AUGLAG with the algorithm as its subsidiary), so a constraint stays a constraint.

#include <exception>
#include <nlopt.hpp>
#include <stdexcept>

#include "tune_internal.hpp"

namespace pamctl::tune::detail {

namespace {

struct Context {
  const Problem* p = nullptr;
  std::vector<double> last_x;
  PointValue last;
  bool have = false;
  std::exception_ptr error;  ///< what ended the run (BudgetSpent, an interrupt, an error)
};

// NLopt calls the objective and the constraints separately for the same x: one evaluation each.
const PointValue& value_at(Context& c, const double* x) {
  const std::vector<double> xv(x, x + c.p->dim);
  if (!c.have || xv != c.last_x) {
    c.last = c.p->batch({xv}).at(0);
    c.last_x = xv;
    c.have = true;
  }
  return c.last;
}

double objective(unsigned, const double* x, double* grad, void* data) {
  auto& c = *static_cast<Context*>(data);
  if (grad) throw std::logic_error("derivative-free algorithms only");
  try {
    return value_at(c, x).objective;
  } catch (...) {
    c.error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

void constraints(unsigned m, double* result, unsigned, const double* x, double* grad, void* data) {
  auto& c = *static_cast<Context*>(data);
  if (grad) throw std::logic_error("derivative-free algorithms only");
  try {
    const PointValue& v = value_at(c, x);
    for (unsigned k = 0; k < m; ++k) result[k] = v.constraints.at(k);
  } catch (...) {
    c.error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

nlopt::algorithm algorithm_named(const std::string& name) {
  if (name == "LN_SBPLX") return nlopt::LN_SBPLX;
  if (name == "LN_BOBYQA") return nlopt::LN_BOBYQA;
  if (name == "LN_COBYLA") return nlopt::LN_COBYLA;
  if (name == "GN_CRS2_LM") return nlopt::GN_CRS2_LM;
  if (name == "GN_ISRES") return nlopt::GN_ISRES;
  throw std::invalid_argument("nlopt: unknown algorithm " + name);
}

std::string result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "converged";
    case nlopt::STOPVAL_REACHED:
      return "objective target reached";
    case nlopt::FTOL_REACHED:
      return "converged (objective tolerance)";
    case nlopt::XTOL_REACHED:
      return "converged (step tolerance)";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget spent";
    case nlopt::MAXTIME_REACHED:
      return "time budget spent";
    default:
      return "stopped (NLopt code " + std::to_string(static_cast<int>(r)) + ")";
  }
}

}  // namespace

std::string run_nlopt(const std::string& name, const Problem& p) {
  const nlopt::algorithm a = algorithm_named(name);
  const bool native = a == nlopt::LN_COBYLA || a == nlopt::GN_ISRES;
  const bool wrap = p.constraints > 0 && !native;
  const auto n = static_cast<unsigned>(p.dim);
  nlopt::srand(p.seed);  // the global algorithms' (CRS2, ISRES) random numbers
  nlopt::opt inner(a, n);
  inner.set_lower_bounds(std::vector<double>(n, 0.0));
  inner.set_upper_bounds(std::vector<double>(n, 1.0));
  const bool local = name.rfind("LN_", 0) == 0;
  if (local) {
    inner.set_xtol_abs(1e-4);  // 1e-4 of each parameter's range
    inner.set_ftol_rel(1e-7);
    inner.set_initial_step(std::vector<double>(n, 0.1));
  }
  if (p.population > 0 && !local) inner.set_population(static_cast<unsigned>(p.population));
  nlopt::opt outer = inner;
  if (wrap) {
    outer = nlopt::opt(nlopt::AUGLAG, n);
    outer.set_lower_bounds(std::vector<double>(n, 0.0));
    outer.set_upper_bounds(std::vector<double>(n, 1.0));
    outer.set_local_optimizer(inner);
    outer.set_xtol_abs(1e-4);
    outer.set_ftol_rel(1e-7);
  }
  Context ctx;
  ctx.p = &p;
  outer.set_min_objective(objective, &ctx);
  if (p.constraints > 0) outer.add_inequality_mconstraint(constraints, &ctx, std::vector<double>(p.constraints, 0.0));
  outer.set_maxeval(static_cast<int>(p.max_evaluations) + 1);  // the driver's budget ends it first
  std::vector<double> x = p.x0;
  double f = 0;
  nlopt::result r = nlopt::FAILURE;
  try {
    r = outer.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
  } catch (const std::exception&) {
    if (!ctx.error) throw;
  }
  if (ctx.error) std::rethrow_exception(ctx.error);
  return result_text(r);
}

}  // namespace pamctl::tune::detail
