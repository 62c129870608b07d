// Command-line checks shared by `lmm render` and `lmm bench`.
#pragma once
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace lmm {

// A positive finite number. CLI11's PositiveNumber says so by printing its
// range, whose upper bound is DBL_MAX written out in full (309 digits).
inline const CLI::Validator kPositiveNumber(
    [](std::string& s) -> std::string {
      double v = 0;
      if (!CLI::detail::lexical_cast(s, v) || !(v > 0) || !std::isfinite(v))
        return "must be a positive number, got " + s;
      return {};
    },
    "POSITIVE");

// A finite number >= 0.
inline const CLI::Validator kNonNegativeNumber(
    [](std::string& s) -> std::string {
      double v = 0;
      if (!CLI::detail::lexical_cast(s, v) || !(v >= 0) || !std::isfinite(v))
        return "must be a finite number >= 0, got " + s;
      return {};
    },
    "NONNEGATIVE");

}  // namespace lmm
