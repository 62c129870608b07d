// Command-line checks shared by `lmm render` and `lmm bench`.
#pragma once
#include <fmt/format.h>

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

// A number in [lo, hi] (NaN and infinities refused: CLI11's Range lets NaN
// through, every comparison with it being false).
inline CLI::Validator number_in(double lo, double hi) {
  const std::string range = fmt::format("[{:g}, {:g}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v) || !(v >= lo && v <= hi))
          return "must be a number in " + range + ", got " + s;
        return {};
      },
      range);
}

// A whole number in lo..hi, said as such for anything else.
inline CLI::Validator whole_number_in(long lo, long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        long v = 0;
        if (!CLI::detail::lexical_cast(s, v) || v < lo || v > hi)
          return "must be a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
                 ", got " + s;
        return {};
      },
      std::to_string(lo) + ".." + std::to_string(hi));
}

// A thread count: a whole number in 1..1024. CLI11's Range says "not in
// range" for a value that is not a number at all.
inline const CLI::Validator kThreadCount(
    [](std::string& s) -> std::string {
      long v = 0;
      if (!CLI::detail::lexical_cast(s, v) || v < 1 || v > 1024)
        return "must be a whole number in 1..1024, got " + s;
      return {};
    },
    "1..1024");

// A name or a path: given empty, it would read as not given at all and the
// scene's or the default setting would be used in silence. `advice` says
// what to give instead.
inline CLI::Validator non_empty(const std::string& advice) {
  return CLI::Validator(
      [advice](std::string& s) -> std::string {
        if (s.empty()) return "is empty; " + advice;
        return {};
      },
      "");
}

}  // namespace lmm
