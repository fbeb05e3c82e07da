#pragma once
/// @file tune_journal.hpp
/// A tuning's evaluations as CSV: history.csv and the journal (journal.csv) that `--resume`
/// replays, one row per evaluation with exact numbers. Internal to `pamctl tune`.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/tune/evaluate.hpp"

namespace pamctl::tune::detail {

std::string csv_header(const Tuning& t);
std::string csv_row(const Tuning& t, std::size_t k, const Evaluation& e);
/// The journal's evaluations (x and the case results; the objective is recombined and checked).
/// A last row cut short (the process was stopped while writing it) is not an evaluation.
std::vector<Evaluation> read_journal(const Tuning& t, const std::filesystem::path& f);

}  // namespace pamctl::tune::detail
