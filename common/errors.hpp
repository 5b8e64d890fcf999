#pragma once
// Errors a user can cause. Every message names the field, the value given and the allowed range,
// so that a hand-written case file can be fixed from the message alone.
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace bagnold {

// A message as printable text: control bytes become \xNN (line breaks and tabs stay). A NUL in a
// value quoted by a message had cut what() off there, losing the reason and the allowed range.
inline std::string printable(std::string_view message) {
  std::string out;
  out.reserve(message.size());
  for (const char ch : message) {
    const auto byte = static_cast<unsigned char>(ch);
    if ((byte < 0x20 && ch != '\n' && ch != '\t') || byte == 0x7f) out += fmt::format("\\x{:02x}", byte);
    else out += ch;
  }
  return out;
}

// Bad input (case file, command line, checkpoint): the command exits non-zero with what(), made
// printable.
class InputError : public std::runtime_error {
public:
  explicit InputError(const std::string& message) : std::runtime_error(printable(message)) {}
  explicit InputError(const char* message) : std::runtime_error(printable(message)) {}
};

// A stop (SIGINT, SIGTERM) asked for before a run has anything to save, such as during the packing:
// the command reports it and exits as a stopped run, with nothing to continue from.
class StopRequested : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Bounds of an allowed interval; open ends are written "(" / ")" in messages.
struct Range {
  double lo;
  double hi;
  bool lo_open = false;
  bool hi_open = false;

  [[nodiscard]] bool contains(double x) const {
    if (!std::isfinite(x)) return false; // NaN and inf are never a usable physical value
    const bool above = lo_open ? x > lo : x >= lo;
    const bool below = hi_open ? x < hi : x <= hi;
    return above && below;
  }
  [[nodiscard]] std::string str() const;

  static Range positive() { return {0.0, INFINITY, true, true}; }
  static Range non_negative() { return {0.0, INFINITY, false, true}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range open_closed(double a, double b) { return {a, b, true, false}; }
  static Range open(double a, double b) { return {a, b, true, true}; }
};

// Throws InputError("<field> = <value> is outside the allowed range <range>") unless value fits.
// Returns the value so that it can be used inline in initialisers.
double require_in_range(std::string_view field, double value, const Range& range);

[[noreturn]] void fail_input(std::string_view field, std::string_view value, std::string_view expected);

} // namespace bagnold
