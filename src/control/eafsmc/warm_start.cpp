/// @file warm_start.cpp
/// EAFSMC's warm start (`controller.warm_start`, docs/interop.md): the consequents of F̂_j, b̂_jk
/// and ĥ_j read back from the FLL/FIS files an earlier run wrote (fuzzy/export.hpp), checked
/// against this configuration's rule grid, into EafsmcConfig::warm_grid and warm_h.

#include <string>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/import.hpp"

namespace pamctl {

void eafsmc_warm_start(EafsmcConfig& c, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::path folder = dir;
  const auto has_systems = [](const fs::path& d) { return fs::exists(d / "F_1.fll") || fs::exists(d / "F_1.fis"); };
  if (!has_systems(folder) && has_systems(dir / "fuzzy")) folder = dir / "fuzzy";  // a run's folder
  if (!fs::is_directory(folder))
    throw InputError(dir.string() + ": no such folder (warm_start takes the fuzzy/ folder of an earlier run)");
  EafsmcConfig cold = c;  // the structure (partitions, gains, rule order) this configuration has
  cold.warm_grid.resize(0, 0);
  cold.warm_h.resize(0, 0);
  const Eafsmc shape(cold);
  const Eigen::Index m = c.lambda.size();
  Eigen::MatrixXd grid(shape.state().grid.rows(), shape.state().grid.cols());
  Eigen::MatrixXd h(shape.state().theta_h.rows(), shape.state().theta_h.cols());
  // fuzzy_systems() lists F_1..F_m, B_11..B_mm (Θ's columns in order), then H_1..H_m (θ_h's).
  const auto systems = shape.fuzzy_systems();
  const auto grid_cols = static_cast<std::size_t>(m + m * m);
  for (std::size_t i = 0; i < systems.size(); ++i) {
    const auto& sys = systems[i];
    fs::path f = folder / (sys.name + ".fll");
    if (!fs::exists(f) && fs::exists(folder / (sys.name + ".fis"))) f = folder / (sys.name + ".fis");
    const std::vector<double> theta = fuzzy::read_consequents(f, sys);
    Eigen::MatrixXd& target = i < grid_cols ? grid : h;
    const auto col = static_cast<Eigen::Index>(i < grid_cols ? i : i - grid_cols);
    for (std::size_t l = 0; l < theta.size(); ++l) target(static_cast<Eigen::Index>(l), col) = theta[l];
  }
  c.warm_start = dir.string();
  c.warm_grid = std::move(grid);
  c.warm_h = std::move(h);
}

}  // namespace pamctl
