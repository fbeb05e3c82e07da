/// @file export.cpp
/// Controller fuzzy systems → fuzzylite engines → FLL / FIS (include/pamctl/fuzzy/export.hpp).

#include "pamctl/fuzzy/export.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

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

namespace {
std::string fll_text(const fl::Engine& e) {
  const FullPrecision precision;
  return fl::FllExporter().toString(&e) + "\n";
}
std::string fis_text(const fl::Engine& e) {
  const FullPrecision precision;
  return fl::FisExporter().toString(&e) + "\n";
}
}  // namespace

std::string to_fll(const Controller::FuzzySystem& s) { return fll_text(*to_fuzzylite_engine(s)); }

std::string to_fis(const Controller::FuzzySystem& s) { return fis_text(*to_fuzzylite_engine(s)); }

bool exportable(const std::vector<Controller::FuzzySystem>& systems, std::string* why) {
  for (const auto& s : systems)
    if (s.consequents.size() > kMaxExportRules) {
      if (why)
        *why = s.name + " has " + std::to_string(s.consequents.size()) + " rules; the FLL/FIS export is limited to " +
               std::to_string(kMaxExportRules) + " rules per system (fuzzylite parses every rule's text)";
      return false;
    }
  return true;
}

std::vector<std::filesystem::path> write_fuzzy_systems(const std::vector<Controller::FuzzySystem>& systems,
                                                       const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> written;
  if (systems.empty()) return written;
  std::filesystem::create_directories(dir);
  if (std::string why; !exportable(systems, &why)) {
    const auto p = dir / "NOT-EXPORTED.txt";
    std::ofstream f(p, std::ios::binary);
    f << "The fuzzy systems of this run are not written as FLL/FIS: " << why << ".\n";
    if (!f) throw std::runtime_error(p.string() + ": cannot write");
    return {p};
  }
  for (const auto& s : systems) {
    const auto engine = to_fuzzylite_engine(s);  // one engine, both formats
    for (const auto& [ext, text] :
         {std::pair<const char*, std::string>{".fll", fll_text(*engine)}, {".fis", fis_text(*engine)}}) {
      const auto p = dir / (s.name + ext);
      std::ofstream f(p, std::ios::binary);
      f << text;
      if (!f) throw std::runtime_error(p.string() + ": cannot write");
      written.push_back(p);
    }
  }
  return written;
}

namespace {

std::string antecedent(const fl::Rule& r) {
  const std::string& t = r.getText();
  return t.substr(0, t.find(" then "));
}

/// Membership of two terms over [lo, hi]: the largest difference at 401 points.
double term_difference(const fl::Term& a, const fl::Term& b, double lo, double hi) {
  double worst = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double x = lo + (hi - lo) * i / 400.0;
    worst = std::max(worst, std::abs(a.membership(x) - b.membership(x)));
  }
  return worst;
}

}  // namespace

std::vector<double> read_consequents(const std::filesystem::path& file, const Controller::FuzzySystem& expected) {
  const std::string where = file.string() + ": ";
  auto fail = [&](const std::string& what) -> void { throw InputError(where + what); };
  if (!std::filesystem::is_regular_file(file)) fail("no such file (the " + expected.name + " system)");
  const std::string ext = file.extension().string();
  if (ext != ".fll" && ext != ".fis") fail("not an FLL or FIS file (allowed extensions: .fll, .fis)");
  std::unique_ptr<fl::Engine> got;
  try {
    got.reset(ext == ".fll" ? fl::FllImporter().fromFile(file.string()) : fl::FisImporter().fromFile(file.string()));
  } catch (const std::exception& e) {
    fail(std::string("fuzzylite cannot import it: ") + e.what());
  }
  const auto want = to_fuzzylite_engine(expected);
  if (got->numberOfInputVariables() != want->numberOfInputVariables())
    fail("has " + std::to_string(got->numberOfInputVariables()) + " inputs, the " + expected.name + " system " +
         std::to_string(want->numberOfInputVariables()));
  for (std::size_t i = 0; i < want->numberOfInputVariables(); ++i) {
    const fl::InputVariable* w = want->getInputVariable(i);
    const fl::InputVariable* g = got->getInputVariable(i);
    if (g->getName() != w->getName())
      fail("input " + std::to_string(i + 1) + " is '" + g->getName() + "', expected '" + w->getName() + "'");
    if (g->numberOfTerms() != w->numberOfTerms())
      fail("input '" + w->getName() + "' has " + std::to_string(g->numberOfTerms()) + " terms, this controller " +
           std::to_string(w->numberOfTerms()));
    // The span the partition covers: the terms' centres ± the largest spacing.
    const auto& mfs = expected.partitions[i]->mfs();
    const double g_i = expected.gains[i];
    double lo = mfs.front().p[0], hi = mfs.front().p[0];
    for (const auto& mf : mfs) {
      lo = std::min(lo, mf.p[0]);
      hi = std::max(hi, mf.p[0]);
    }
    const double pad = hi > lo ? hi - lo : 1.0;
    lo = (lo - pad) / g_i;
    hi = (hi + pad) / g_i;
    if (lo > hi) std::swap(lo, hi);
    for (std::size_t t = 0; t < w->numberOfTerms(); ++t) {
      const fl::Term* tw = w->getTerm(t);
      const fl::Term* tg = g->getTerm(t);
      if (tg->getName() != tw->getName() || tg->className() != tw->className())
        fail("input '" + w->getName() + "' term " + std::to_string(t + 1) + " is " + tg->getName() + " " +
             tg->className() + ", this controller has " + tw->getName() + " " + tw->className());
      if (const double d = term_difference(*tg, *tw, lo, hi); !(d <= 1e-9))
        fail("input '" + w->getName() + "' term " + tw->getName() + ": membership differs from this controller's by " +
             std::to_string(d) + " (other membership functions or premise gains)");
    }
  }
  if (got->numberOfOutputVariables() != 1)
    fail("has " + std::to_string(got->numberOfOutputVariables()) + " outputs, expected 1");
  if (got->numberOfRuleBlocks() != 1)
    fail("has " + std::to_string(got->numberOfRuleBlocks()) + " rule blocks, expected 1");
  const fl::RuleBlock* rg = got->getRuleBlock(0);
  const fl::RuleBlock* rw = want->getRuleBlock(0);
  if (rg->numberOfRules() != rw->numberOfRules())
    fail("has " + std::to_string(rg->numberOfRules()) + " rules, the " + expected.name + " system " +
         std::to_string(rw->numberOfRules()));
  const fl::OutputVariable* y = got->getOutputVariable(0);
  std::vector<double> theta(rw->numberOfRules());
  for (std::size_t l = 0; l < theta.size(); ++l) {
    const fl::Rule* r = rg->getRule(l);
    if (antecedent(*r) != antecedent(*rw->getRule(l)))
      fail("rule " + std::to_string(l + 1) + " is '" + r->getText() + "', expected '" + antecedent(*rw->getRule(l)) +
           " then ...'");
    // The consequent "y is C<l>" (a FIS rule may add "with <weight>", which must be 1).
    std::istringstream consequent(r->getText().substr(r->getText().find(" then ") + 6));
    std::string variable, is, term_name;
    consequent >> variable >> is >> term_name;
    if (r->getWeight() != 1.0)
      fail("rule " + std::to_string(l + 1) + " has weight " + std::to_string(r->getWeight()) + ", expected 1");
    const auto* c = dynamic_cast<const fl::Constant*>(y->hasTerm(term_name) ? y->getTerm(term_name) : nullptr);
    if (c == nullptr)
      fail("rule " + std::to_string(l + 1) + ": its consequent '" + term_name + "' is not a Constant term");
    theta[l] = c->getValue();
    if (!std::isfinite(theta[l]))
      fail("rule " + std::to_string(l + 1) + ": consequent " + term_name + " is not finite");
  }
  return theta;
}

}  // namespace pamctl::fuzzy
