#pragma once
/// @file controller_figures.hpp
/// The figures of a run's final controller as gnuplot scripts, not yet run (private to the
/// library: `pamctl reproduce` draws them with its other figures).

#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/report/plot.hpp"

namespace pamctl {

class Controller;

/// What write_controller_figures draws (study/run.hpp), without drawing it: writes the data
/// files (membership CSVs, surfaces.csv) into `dir` and returns the scripts that draw them into
/// dir/plots (created).
std::vector<PlotScript> controller_figure_scripts(const Controller& ctrl, const std::filesystem::path& dir,
                                                  const std::string& title, bool svg);

}  // namespace pamctl
