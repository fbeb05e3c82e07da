#pragma once
/// @file tuning.hpp
/// `pamctl tune` (docs/tuning.md), every part: the tuning file (tuning_file.hpp), an evaluation
/// (evaluate.hpp), the optimisers (backends.hpp) and the driver (tune_run.hpp). An umbrella for
/// the tool and the tests.

#include "pamctl/tune/backends.hpp"
#include "pamctl/tune/evaluate.hpp"
#include "pamctl/tune/tune_run.hpp"
#include "pamctl/tune/tuning_file.hpp"
