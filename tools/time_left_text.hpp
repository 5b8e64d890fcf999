#pragma once
// A time left for progress lines, in the unit that suits it ("40 s", "12.5 min", "3.2 h", "5.1 days",
// "190 years", "2.3e+04 years"): a long run's estimate stays short to read, whatever its length.
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace bagnold {

inline std::string time_left_text(double seconds) {
  if (!(seconds >= 0.0) || std::isinf(seconds)) return "?";
  if (seconds < 90.0) return fmt::format("{:.0f} s", seconds);
  if (seconds < 90.0 * 60.0) return fmt::format("{:.1f} min", seconds / 60.0);
  if (seconds < 48.0 * 3600.0) return fmt::format("{:.1f} h", seconds / 3600.0);
  const double days = seconds / 86400.0;
  if (days < 730.0) return fmt::format("{:.1f} days", days);
  const double years = days / 365.25;
  return years < 1e4 ? fmt::format("{:.0f} years", years) : fmt::format("{:.2g} years", years);
}

} // namespace bagnold
