#pragma once
/// @file backends.hpp
/// The optimisers `pamctl tune` can use (NLopt's and pagmo2's algorithms, one row each in
/// backends.cpp).

#include <string>
#include <utility>
#include <vector>

namespace pamctl::tune {

/// The algorithm names `algorithm:` accepts, with a one-line description each.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> algorithms();

}  // namespace pamctl::tune
