/// @file export.cpp
/// Controller fuzzy systems → fuzzylite engines → FLL / FIS (include/pamctl/fuzzy/export.hpp).

#include "pamctl/fuzzy/export.hpp"

#include <fl/Headers.h>

#include <cmath>
#include <fstream>

#include "pamctl/error.hpp"
#include "pamctl/fuzzy/membership.hpp"

namespace pamctl::fuzzy {

namespace {

fl::Term* term(const MembershipFunction& mf, double g) {
  const double c = mf.p[0] / g, w = mf.p[1] / g;
  switch (mf.shape) {
    case MfShape::Gaussian:
      return new fl::Gaussian(mf.name, c, w / std::sqrt(2.0));
    case MfShape::SigmoidLeft:
      return new fl::Sigmoid(mf.name, c, -2.0 / w);
    case MfShape::SigmoidRight:
      return new fl::Sigmoid(mf.name, c, 2.0 / w);
    case MfShape::Triangular: {
      // pamctl's triangle (a, b, c) with a = b (or b = c) is a shoulder: 1 on the whole side, what
      // a saturated input sees. fuzzylite's Trapezoid with infinite outer vertices is that shoulder.
      const double a = mf.p[0] / g, b = mf.p[1] / g, t = mf.p[2] / g, inf = fl::inf;
      if (mf.p[0] == mf.p[1]) return new fl::Trapezoid(mf.name, -inf, -inf, b, t);
      if (mf.p[1] == mf.p[2]) return new fl::Trapezoid(mf.name, a, b, inf, inf);
      return new fl::Triangle(mf.name, a, b, t);
    }
  }
  throw InputError("fuzzy export: membership function " + mf.name + " has an unknown shape");
}

// fuzzylite writes numbers in fixed notation with fl::fuzzylite::decimals() digits (3 by
// default), which keeps only a few significant digits of a small consequent: while exporting,
// scientific notation with 16 decimals (17 significant digits), so every constant reads back as
// the same double.
class FullPrecision {
 public:
  FullPrecision() : decimals_(fl::fuzzylite::decimals()), format_(fl::fuzzylite::scalarFormat()) {
    fl::fuzzylite::setDecimals(16);
    fl::fuzzylite::setScalarFormat(std::ios_base::scientific);
  }
  ~FullPrecision() {
    fl::fuzzylite::setDecimals(decimals_);
    fl::fuzzylite::setScalarFormat(format_);
  }
  FullPrecision(const FullPrecision&) = delete;
  FullPrecision& operator=(const FullPrecision&) = delete;

 private:
  int decimals_;
  std::ios_base::fmtflags format_;
};

}  // namespace

std::unique_ptr<fl::Engine> to_fuzzylite_engine(const Controller::FuzzySystem& s) {
  auto engine = std::make_unique<fl::Engine>(s.name);
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < s.inputs.size(); ++i) {
    auto* in = new fl::InputVariable(s.inputs[i], -1e6, 1e6);
    in->setLockValueInRange(false);
    for (const auto& mf : s.partitions[i]->mfs()) in->addTerm(term(mf, s.gains[i]));
    engine->addInputVariable(in);
    k.push_back(s.partitions[i]->size());
  }
  auto* out = new fl::OutputVariable("y", -1e6, 1e6);
  out->setLockValueInRange(false);
  out->setLockPreviousValue(false);
  out->setDefaultValue(fl::nan);
  out->setAggregation(fl::null);
  out->setDefuzzifier(new fl::WeightedAverage(fl::WeightedAverage::TakagiSugeno));
  for (std::size_t l = 0; l < s.consequents.size(); ++l)
    out->addTerm(new fl::Constant("C" + std::to_string(l), s.consequents[l]));
  engine->addOutputVariable(out);
  auto* rules = new fl::RuleBlock("rules");
  rules->setConjunction(new fl::AlgebraicProduct);
  rules->setDisjunction(fl::null);
  rules->setImplication(fl::null);  // Takagi–Sugeno: the weighted average takes the firing degrees
  rules->setActivation(new fl::General);
  engine->addRuleBlock(rules);
  for (std::size_t l = 0; l < s.consequents.size(); ++l) {
    std::string text = "if";
    std::size_t rest = l, stride = s.consequents.size();
    for (std::size_t i = 0; i < k.size(); ++i) {  // digits of l, the first input slowest
      stride /= k[i];
      const std::size_t a = rest / stride;
      rest %= stride;
      text += (i ? " and " : " ") + s.inputs[i] + " is " + s.partitions[i]->mfs()[a].name;
    }
    text += " then y is C" + std::to_string(l);
    rules->addRule(fl::Rule::parse(text, engine.get()));
  }
  return engine;
}

std::string to_fll(const Controller::FuzzySystem& s) {
  const FullPrecision precision;
  const auto e = to_fuzzylite_engine(s);
  return fl::FllExporter().toString(e.get()) + "\n";
}

std::string to_fis(const Controller::FuzzySystem& s) {
  const FullPrecision precision;
  const auto e = to_fuzzylite_engine(s);
  return fl::FisExporter().toString(e.get()) + "\n";
}

std::vector<std::filesystem::path> write_fuzzy_systems(const std::vector<Controller::FuzzySystem>& systems,
                                                       const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> written;
  if (systems.empty()) return written;
  std::filesystem::create_directories(dir);
  for (const auto& s : systems)
    for (const auto& [ext, text] : {std::pair<const char*, std::string>{".fll", to_fll(s)}, {".fis", to_fis(s)}}) {
      const auto p = dir / (s.name + ext);
      std::ofstream f(p, std::ios::binary);
      f << text;
      if (!f) throw std::runtime_error(p.string() + ": cannot write");
      written.push_back(p);
    }
  return written;
}

}  // namespace pamctl::fuzzy
