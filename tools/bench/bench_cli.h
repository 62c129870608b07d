// The `lmm bench` subcommand's options (CLI11), kept beside the bench so that
// tools/lmm_main.cpp only registers it.
#pragma once
#include <CLI/CLI.hpp>

#include "tools/bench/bench.h"

namespace lmm::bench {

// Adds `bench` to `app`; its options fill `o`.
CLI::App* add_subcommand(CLI::App& app, Options& o);
// Applies the --quick preset to the filters not given, then runs the bench.
int run_subcommand(const CLI::App& sub, Options& o, int argc, char** argv);

}  // namespace lmm::bench
