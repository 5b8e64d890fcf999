// libFuzzer target: the case-file parser and the `--set` overrides (common/io/case_file.hpp).
// Input: case text, then optionally a NUL byte and override lines ("section.key=value", one per
// line). Bad input must raise InputError, nothing else; an accepted case must round-trip through
// to_ini, and the checks a run makes before it starts must also only raise InputError.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "common/errors.hpp"
#include "common/io/case_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto nul = input.find('\0');
  const std::string_view text = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string_view::npos) {
    std::string_view rest = input.substr(nul + 1);
    while (!rest.empty()) {
      const auto eol = rest.find('\n');
      overrides.emplace_back(rest.substr(0, eol));
      rest = eol == std::string_view::npos ? std::string_view{} : rest.substr(eol + 1);
    }
  }
  bagnold::Case c;
  try {
    c = bagnold::parse_case(text, overrides, "fuzz");
  } catch (const bagnold::InputError&) {
    return 0;
  }
  // What parse_case accepts, to_ini writes and parse_case reads back to the same case.
  const bagnold::Case again = bagnold::parse_case(bagnold::to_ini(c), {}, "fuzz round trip");
  if (!(again == c)) std::abort();
  try {
    // The material and the packing check (no simulation): only InputError may come out. Skip huge N:
    // the packing check itself is cheap, but keep the fuzzer fast.
    if (c.state.N <= 100000) bagnold::check_case_can_run(c);
  } catch (const bagnold::InputError&) {}
  return 0;
}
