/// @file export.cpp
/// Controller fuzzy systems → fuzzylite engines → FLL / FIS (include/pamctl/fuzzy/export.hpp).

#include "pamctl/fuzzy/export.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>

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
      const double a = mf.p[0] / g, b = mf.p[1] / g, t = mf.p[2] / g;
      if (mf.p[0] == mf.p[1] || mf.p[1] == mf.p[2]) {
        // pamctl's triangle (a, b, c) with a = b (or b = c) is a shoulder: 1 on the whole outer
        // side, what a saturated input sees. A Trapezoid whose two outer vertices lie beyond the
        // input's range (±kExportRange, and beyond the triangle): over the range the same
        // membership, and finite, which the Fuzzy Logic Toolbox's and the fuzzy-logic-toolkit's
        // trapmf need. restore_shoulders() makes them infinite again.
        const double m = std::max({kExportRange, std::abs(a), std::abs(t)});
        if (mf.p[0] == mf.p[1]) return new fl::Trapezoid(mf.name, -3.0 * m, -2.0 * m, b, t);
        return new fl::Trapezoid(mf.name, a, b, 2.0 * m, 3.0 * m);
      }
      return new fl::Triangle(mf.name, a, b, t);
    }
  }
  throw InputError("fuzzy export: membership function " + mf.name + " has an unknown shape");
}

// fuzzylite writes numbers in fixed notation with fl::fuzzylite::decimals() digits (3 by
// default), which keeps only a few significant digits of a small consequent: while exporting,
// scientific notation with 16 decimals (17 significant digits), so every constant reads back as
// the same double. fuzzylite keeps that setting in process-wide globals, so the exports of runs on
// several threads (pamctl reproduce, campaigns) take turns: one lock for as long as the setting is
// changed (a run's export while another thread restored 3 decimals wrote 3-decimal files).
class FullPrecision {
 public:
  FullPrecision() : lock_(mutex()), decimals_(fl::fuzzylite::decimals()), format_(fl::fuzzylite::scalarFormat()) {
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
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  int decimals_;
  std::ios_base::fmtflags format_;
};

}  // namespace

std::unique_ptr<fl::Engine> to_fuzzylite_engine(const FuzzySystem& s) {
  auto engine = std::make_unique<fl::Engine>(s.name);
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < s.inputs.size(); ++i) {
    auto* in = new fl::InputVariable(s.inputs[i], -kExportRange, kExportRange);
    in->setLockValueInRange(false);
    for (const auto& mf : s.partitions[i]->mfs()) in->addTerm(term(mf, s.gains[i]));
    engine->addInputVariable(in);
    k.push_back(s.partitions[i]->size());
  }
  auto* out = new fl::OutputVariable("y", -kExportRange, kExportRange);
  out->setLockValueInRange(false);
  out->setLockPreviousValue(false);
  out->setDefaultValue(fl::nan);
  // Rules with the same consequent: fuzzylite keeps one activated term per rule (each rule has
  // its own Constant), but the fuzzy-logic-toolkit (and the Fuzzy Logic Toolbox) merge rules whose
  // consequents are equal numbers into one, with the aggregation of their firing strengths: the sum
  // keeps the weighted average; 'max' would drop all but the strongest.
  out->setAggregation(new fl::UnboundedSum);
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

std::size_t restore_shoulders(fl::Engine& e) {
  std::size_t restored = 0;
  for (fl::InputVariable* in : e.inputVariables()) {
    const double lo = in->getMinimum(), hi = in->getMaximum();
    for (fl::Term* t : in->terms()) {
      auto* z = dynamic_cast<fl::Trapezoid*>(t);
      if (z == nullptr) continue;
      if (z->getVertexA() < lo && z->getVertexB() < lo && z->getVertexB() <= z->getVertexC()) {
        z->setVertexA(-fl::inf);
        z->setVertexB(-fl::inf);
        ++restored;
      } else if (z->getVertexD() > hi && z->getVertexC() > hi && z->getVertexC() >= z->getVertexB()) {
        z->setVertexC(fl::inf);
        z->setVertexD(fl::inf);
        ++restored;
      }
    }
  }
  return restored;
}

namespace {

// The shoulders of e (restore_shoulders' rule) for the comment at the top of each file: e.g.
// "s1 NB, PB; ds1 NB, PB"; empty when there are none.
std::string shoulder_list(const fl::Engine& e) {
  std::string list;
  for (const fl::InputVariable* in : e.inputVariables()) {
    std::string names;
    for (const fl::Term* t : in->terms())
      if (const auto* z = dynamic_cast<const fl::Trapezoid*>(t);
          z && ((z->getVertexA() < in->getMinimum() && z->getVertexB() < in->getMinimum()) ||
                (z->getVertexC() > in->getMaximum() && z->getVertexD() > in->getMaximum())))
        names += (names.empty() ? "" : ", ") + t->getName();
    if (!names.empty()) list += (list.empty() ? "" : "; ") + in->getName() + " " + names;
  }
  return list;
}

std::string shoulder_note(const fl::Engine& e, char comment) {
  const std::string list = shoulder_list(e);
  if (list.empty()) return "";
  char range[32];
  std::snprintf(range, sizeof range, "%.0f", kExportRange);
  return std::string(1, comment) + " pamctl: shoulders (membership 1 on the whole outer side): " + list + ".\n" +
         comment + " Their outer vertices lie beyond the input's range (+-" + range +
         "), so they are finite; pamctl reads them back as infinite (fuzzy::restore_shoulders).\n";
}

std::string fll_text(const fl::Engine& e) {
  const FullPrecision precision;
  return shoulder_note(e, '#') + fl::FllExporter().toString(&e) + "\n";
}
std::string fis_text(const fl::Engine& e) {
  const FullPrecision precision;
  return shoulder_note(e, '%') + fl::FisExporter().toString(&e) + "\n";
}
}  // namespace

std::string to_fll(const FuzzySystem& s) { return fll_text(*to_fuzzylite_engine(s)); }

std::string to_fis(const FuzzySystem& s) { return fis_text(*to_fuzzylite_engine(s)); }

bool exportable(const std::vector<FuzzySystem>& systems, std::string* why) {
  for (const auto& s : systems)
    if (s.consequents.size() > kMaxExportRules) {
      if (why)
        *why = s.name + " has " + std::to_string(s.consequents.size()) + " rules; the FLL/FIS export is limited to " +
               std::to_string(kMaxExportRules) + " rules per system (fuzzylite parses every rule's text)";
      return false;
    }
  return true;
}

std::vector<std::filesystem::path> write_fuzzy_systems(const std::vector<FuzzySystem>& systems,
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

}  // namespace pamctl::fuzzy
