// The C++ side of the Octave FIS check (CTest octave.fis, tests/octave/fis.sh): runs one
// scenario per exported system kind through run_scenario (what `pamctl run` does, so each run's
// fuzzy/ folder holds the FLL and FIS files a user takes out), and for every system writes
// random input points with pamctl's own value there (Eafsmc::evaluate, or the FSMC family's
// FuzzySlidingModeController::table_output) and fuzzylite's, from the FLL and from the FIS file
// (fuzzylite's importers, firing threshold 0). check_fis.m then evaluates the FIS files with the
// fuzzy-logic-toolkit's readfis + evalfis at the same points.
//
// Usage: [PAMCTL_FIS_POINTS=N] pamctl_fis_points SOURCE_DIR OUT_DIR
// Writes OUT_DIR/<case>/ (the run's result), OUT_DIR/<case>/points/<system>.csv (columns: the
// inputs, pamctl, fuzzylite_fll, fuzzylite_fis; %.17g) and OUT_DIR/systems.txt (one
// "<case>/<system>" a line).
#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

struct Case {
  std::string name;
  Scenario scenario;
};

std::unique_ptr<fl::Engine> import(const fs::path& f) {
  std::unique_ptr<fl::Engine> e(f.extension() == ".fll" ? fl::FllImporter().fromFile(f.string())
                                                        : fl::FisImporter().fromFile(f.string()));
  if (f.extension() == ".fis") {  // FIS has no "not locked": as the FLL says (docs/interop.md)
    for (auto* in : e->inputVariables()) in->setLockValueInRange(false);
    e->getOutputVariable(0)->setLockValueInRange(false);
  }
  return e;
}

double fuzzylite_value(fl::Engine& e, const std::vector<double>& x) {
  for (std::size_t i = 0; i < x.size(); ++i) e.getInputVariable(i)->setValue(x[i]);
  e.process();
  return e.getOutputVariable(0)->getValue();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: pamctl_fis_points SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path src = argv[1], out = argv[2];
  const fs::path paper = src / "scenarios/paper-eafsmc.yaml", rig = src / "scenarios/robustness/nominal.yaml";
  std::vector<Case> cases;
  cases.push_back({"paper-eafsmc", load_scenario(paper)});
  cases.push_back({"rig-eafsmc", load_scenario(rig)});
  // The 3-link arm: 343 rules per grid system; 2 s of its steps are enough to adapt them.
  cases.push_back({"arm3-eafsmc", with_settings(load_scenario(src / "scenarios/arm3-eafsmc.yaml"),
                                                {{"simulation.duration", "2"}, {"metrics.from", "0"}}, "octave.fis")});
  cases.push_back({"paper-fsmc", with_controller(load_scenario(paper), "fsmc")});
  cases.push_back({"paper-sofsmc", with_controller(load_scenario(paper), "sofsmc")});
  cases.push_back({"rig-asofsmc", with_controller(load_scenario(rig), "asofsmc")});
  cases.push_back(
      {"paper-fsmc-e-de-all", with_controller_section(load_scenario(paper), "{type: fsmc, input_set: e-de-all}")});
  cases.push_back(
      {"paper-sofsmc-e-de-all", with_controller_section(load_scenario(paper), "{type: sofsmc, input_set: e-de-all}")});
  cases.push_back(
      {"rig-asofsmc-e-de-all", with_controller_section(load_scenario(rig), "{type: asofsmc, input_set: e-de-all}")});

  const char* env = std::getenv("PAMCTL_FIS_POINTS");
  const int every = env ? std::atoi(env) : 0;
  fl::fuzzylite::setMachEps(0.0);  // keep every rule's firing, as pamctl does
  fs::create_directories(out);
  std::ofstream manifest(out / "systems.txt", std::ios::binary);
  RunOptions o;
  o.plots = false;
  o.lyapunov = false;
  o.force = true;
  std::mt19937_64 rng(31);
  for (const auto& c : cases) {
    const RunOutcome r = run_scenario(c.scenario, out / c.name, o);
    if (r.sim.aborted) {
      std::fprintf(stderr, "fis_points: the %s run aborted\n", c.name.c_str());
      return 1;
    }
    const Controller* law = r.final_controller.get();
    if (const auto* drive = dynamic_cast<const PamDrive*>(law)) law = &drive->inner();  // the rig drives in volts
    const auto* eaf = dynamic_cast<const Eafsmc*>(law);
    const auto* fsmc = dynamic_cast<const FuzzySlidingModeController*>(law);
    const auto systems = introspect(*law).fuzzy_systems();
    fs::create_directories(out / c.name / "points");
    double worst = 0.0;
    for (std::size_t k = 0; k < systems.size(); ++k) {
      const auto& sys = systems[k];
      auto fll = import(out / c.name / "fuzzy" / (sys.name + ".fll"));
      auto fis = import(out / c.name / "fuzzy" / (sys.name + ".fis"));
      const std::size_t n = sys.inputs.size();
      // Inside the partitions and beyond (EAFSMC's premise gain × s over ±3; the FSMC family's
      // saturation at ±1, to 1.5 × beyond it, on its flat shoulders). Octave's evalfis walks
      // every rule and input per point (about 0.3 ms per rule here): fewer points for larger
      // systems, or PAMCTL_FIS_POINTS points for every system.
      const std::size_t rules = sys.consequents.size();
      const int points = every > 0 ? every : rules > 1000 ? 2 : rules > 100 ? 6 : 30;
      std::uniform_real_distribution<double> u(eaf ? -3.0 : -1.5, eaf ? 3.0 : 1.5);
      std::ofstream csv(out / c.name / "points" / (sys.name + ".csv"), std::ios::binary);
      for (std::size_t i = 0; i < n; ++i) csv << sys.inputs[i] << ',';
      csv << "pamctl,fuzzylite_fll,fuzzylite_fis\n";
      std::vector<double> x(n);
      double max_abs = 0.0, max_diff = 0.0;
      for (int p = 0; p < points; ++p) {
        for (std::size_t i = 0; i < n; ++i) x[i] = u(rng) / sys.gains[i];
        double ours = 0.0;
        if (eaf) {
          // F_j, B_jk over (s_1 … s_m); H_j over s_j alone.
          const auto m = static_cast<Eigen::Index>(eaf->config().lambda.size());
          Eigen::VectorXd s = Eigen::VectorXd::Zero(m), F, H;
          Eigen::MatrixXd B;
          const Eigen::Index j = sys.name[2] - '1';
          if (sys.name[0] == 'H')
            s[j] = x[0];
          else
            for (Eigen::Index i = 0; i < m; ++i) s[i] = x[static_cast<std::size_t>(i)];
          eaf->evaluate(s, F, B, H);
          ours = sys.name[0] == 'F' ? F[j] : sys.name[0] == 'H' ? H[j] : B(j, sys.name[3] - '1');
        } else {
          ours = fsmc->table_output(k, x);
        }
        const double a = fuzzylite_value(*fll, x), b = fuzzylite_value(*fis, x);
        char line[128];
        for (const double v : x) {
          std::snprintf(line, sizeof line, "%.17g,", v);
          csv << line;
        }
        std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", ours, a, b);
        csv << line;
        max_abs = std::max(max_abs, std::abs(ours));
        max_diff = std::max({max_diff, std::abs(a - ours), std::abs(b - ours)});
      }
      worst = std::max(worst, max_diff / (max_abs > 0 ? max_abs : 1.0));
      manifest << c.name << '/' << sys.name << '\n';
    }
    std::printf("%-22s %zu systems: max |fuzzylite - pamctl| / max |pamctl| = %.2g\n", c.name.c_str(), systems.size(),
                worst);
  }
  return manifest ? 0 : 1;
}
