/// @file introspection.cpp
/// The study hooks' defaults for a controller without any, and the wrapped Lyapunov repeat
/// (include/pamctl/control/introspection.hpp).

#include "pamctl/control/introspection.hpp"

namespace pamctl {

const ControllerIntrospection& introspect(const Controller& c) noexcept {
  static const ControllerIntrospection nothing_to_report;
  const ControllerIntrospection* i = c.introspection();
  return i ? *i : nothing_to_report;
}

LyapunovRerun lyapunov_rerun_of(const Controller& c) {
  LyapunovRerun r = introspect(c).lyapunov_rerun();
  if (r.controller) r.controller = c.rewrap(std::move(r.controller));
  return r;
}

}  // namespace pamctl
