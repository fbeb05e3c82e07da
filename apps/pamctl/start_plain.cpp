/// @file start_plain.cpp
/// `pamctl`'s start (start.hpp): nothing to set up; a campaign's runs go to this process's threads.

#include "start.hpp"

namespace pamctl::cli {

std::shared_ptr<void> start_tool(int*, char***) { return nullptr; }

}  // namespace pamctl::cli
