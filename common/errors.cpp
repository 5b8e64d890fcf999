#include "common/errors.hpp"

namespace bagnold {

namespace {
std::string bound(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{}", x);
}
} // namespace

std::string Range::str() const {
  return fmt::format("{}{}, {}{}", lo_open ? '(' : '[', bound(lo), bound(hi), hi_open ? ')' : ']');
}

double require_in_range(std::string_view field, double value, const Range& range) {
  if (!range.contains(value))
    throw InputError(fmt::format("{} = {} is outside the allowed range {}", field, value, range.str()));
  return value;
}

void fail_input(std::string_view field, std::string_view value, std::string_view expected) {
  throw InputError(fmt::format("{} = '{}' is invalid: expected {}", field, value, expected));
}

} // namespace bagnold
