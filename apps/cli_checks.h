// Number checks for the command line with messages a person can act on. CLI11's own
// PositiveNumber and NonNegativeNumber say "Value 0 not in range 0.000000 to 1797693134862315..."
// (300 digits) and call text that is not a number out of range.
#pragma once

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <string>

namespace skyear {

// A number in [lo, hi] (`unit` is said after the bounds); `lo_open`: lo itself excluded.
inline CLI::Validator NumberIn(double lo, double hi, bool lo_open = false, const std::string& unit = "") {
  auto show = [](double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  const std::string u = unit.empty() ? "" : " " + unit;
  const std::string range = std::isinf(hi) ? (lo_open ? "> " : ">= ") + show(lo) + u
                                           : (lo_open ? "in (" : "in [") + show(lo) + ", " + show(hi) + "]" + u;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0;
        const char* b = text.data();
        const char* e = text.data() + text.size();
        const auto [end, ec] = std::from_chars(b, e, v);
        if (text.empty() || ec != std::errc() || end != e || !std::isfinite(v)) return "expected a number " + range + ", got '" + text + "'";
        if (v < lo || (lo_open && v == lo) || v > hi) return "expected a number " + range + ", got " + text;
        return "";
      },
      "NUMBER " + range);
}

inline CLI::Validator Positive(const std::string& unit = "", double hi = INFINITY) { return NumberIn(0, hi, true, unit); }
inline CLI::Validator NonNegative(const std::string& unit = "", double hi = INFINITY) { return NumberIn(0, hi, false, unit); }

}  // namespace skyear
