#pragma once
// CLI11 validators shared by the `measure` and `fit` mains: finite numbers and integers in a range, with the range in
// `--help` and in the one-line error ("--gr-dr: 0 is out of range; accepted: finite number in [0.0001, 1] d").
// CLI::Range is not used because it accepts NaN and prints its bounds with std::to_string (1e-7 as "0.000000").
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

namespace silbert::analysis::cli {

// A bound as a person writes it: 1000000 rather than 1e+06, 1e-07 rather than 0.000000.
inline std::string num(double v) {
  std::ostringstream s;
  if (std::abs(v) >= 1 && std::abs(v) < 1e15 && v == std::floor(v)) s << static_cast<long long>(v);
  else s << v;
  return s.str();
}

// "in (lo, hi] unit": the accepted range of a real option.
inline std::string real_range(double lo, double hi, bool lo_open, bool hi_open, const std::string& unit = "") {
  return std::string("in ") + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]") +
         (unit.empty() ? "" : " " + unit);
}

// A finite real in [lo, hi] (an open end when lo_open / hi_open). NaN and infinities are refused.
inline CLI::Validator real_in(double lo, double hi, bool lo_open = false, bool hi_open = false,
                              const std::string& unit = "") {
  const std::string range = real_range(lo, hi, lo_open, hi_open, unit);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(in.c_str(), &end);
        const bool parsed = !in.empty() && end == in.c_str() + in.size();
        const bool ok = parsed && std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
        if (ok) return {};
        return "'" + in + "' is " + (parsed ? "out of range" : "not a number") + "; accepted: finite number " + range;
      },
      range);
}

// An integer in [lo, hi].
inline CLI::Validator int_in(long long lo, long long hi, const std::string& unit = "") {
  const std::string range =
      "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(in.c_str(), &end, 10);
        const bool parsed = !in.empty() && end == in.c_str() + in.size() && errno != ERANGE;
        if (parsed && v >= lo && v <= hi) return {};
        return "'" + in + "' is " + (parsed ? "out of range" : "not an integer") + "; accepted: integer " + range;
      },
      range);
}

// A CLI11 error as one line: its message with any line breaks folded into spaces.
inline std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  for (auto& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

}  // namespace silbert::analysis::cli
