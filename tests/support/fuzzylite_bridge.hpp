#pragma once
/// @file fuzzylite_bridge.hpp
/// What the fuzzylite cross-checks (tests/fuzzy/test_fuzzy.cpp) and the fuzzylite benchmark
/// (bench/bench_fuzzylite.cpp) share: pamctl membership functions as fuzzylite terms, and a guard
/// for fuzzylite's activation threshold. Test and benchmark support only, not part of the library.
#include <fl/Headers.h>

#include <cmath>
#include <stdexcept>

#include "pamctl/fuzzy/membership.hpp"

namespace pamctl::test_support {

/// fuzzylite's Rule::trigger skips rules whose activation degree is not greater than 0 within
/// fl::fuzzylite::macheps() (1e-6 by default), which would drop the small but nonzero firings
/// that GridBasis keeps. Comparisons therefore run with macheps = 0; the guard restores it.
class MachEpsGuard {
 public:
  explicit MachEpsGuard(fl::scalar eps) : old_(fl::fuzzylite::macheps()) { fl::fuzzylite::setMachEps(eps); }
  ~MachEpsGuard() { fl::fuzzylite::setMachEps(old_); }
  MachEpsGuard(const MachEpsGuard&) = delete;
  MachEpsGuard& operator=(const MachEpsGuard&) = delete;

 private:
  fl::scalar old_;
};

/// The fuzzylite term of a pamctl MF (the caller owns it): Gaussian σ = w/√2 (ours is
/// exp(−((x − c)/w)²)), sigmoids with slope ∓2/w. Throws std::logic_error for a triangle
/// (fuzzylite's Triangle has no shoulder convention matching ours; eq 46 has none).
inline fl::Term* to_fuzzylite(const fuzzy::MembershipFunction& mf) {
  switch (mf.shape) {
    case fuzzy::MfShape::Gaussian:
      return new fl::Gaussian(mf.name, mf.p[0], mf.p[1] / std::sqrt(2.0));
    case fuzzy::MfShape::SigmoidLeft:
      return new fl::Sigmoid(mf.name, mf.p[0], -2.0 / mf.p[1]);
    case fuzzy::MfShape::SigmoidRight:
      return new fl::Sigmoid(mf.name, mf.p[0], 2.0 / mf.p[1]);
    case fuzzy::MfShape::Triangular:
      break;
  }
  throw std::logic_error("no fuzzylite term for " + mf.name);
}

}  // namespace pamctl::test_support
