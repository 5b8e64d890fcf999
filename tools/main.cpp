// bagnold: hard- and soft-particle simulation of granular shear flow, and the regime map between them.
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <string_view>

#include <boost/program_options/errors.hpp>
#include <fmt/format.h>

#include "common/errors.hpp"
#include "tools/commands.hpp"

namespace {

constexpr std::string_view usage = R"(usage: bagnold <command> [options]

commands:
  collide   one binary collision through a contact law; prints predicted and measured e and t_c
  run       one case (CASE.ini [--set section.key=value]...) through either engine
  study     sweeps of matched hard/soft cases and the regime map
  bench     throughput of an engine on a standard case
  advise    from a computed regime map: may your material and flow be simulated with hard particles?

`bagnold <command> --help` describes each command.
)";

struct Command {
  std::string_view name;
  int (*entry)(const bagnold::cli::Arguments&);
};

constexpr Command commands[] = {
    {"collide", bagnold::cli::collide}, {"run", bagnold::cli::run},       {"study", bagnold::cli::study},
    {"bench", bagnold::cli::bench},     {"advise", bagnold::cli::advise},
};

} // namespace

int main(int argc, char** argv) {
  using namespace bagnold::cli;
  if (argc < 2) {
    std::fputs(usage.data(), stderr);
    return exit_bad_input;
  }
  const std::string_view name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    std::fputs(usage.data(), stdout);
    return exit_ok;
  }
  for (const auto& command : commands) {
    if (command.name != name) continue;
    const Arguments args(argv + 2, argv + argc);
    try {
      return command.entry(args);
    } catch (const bagnold::InputError& e) {
      fmt::print(stderr, "bagnold {}: error: {}\n", name, bagnold::printable(e.what()));
      return exit_bad_input;
    } catch (const boost::program_options::error& e) {
      fmt::print(stderr, "bagnold {}: error: {} (see `bagnold {} --help`)\n", name, bagnold::printable(e.what()), name);
      return exit_bad_input;
    } catch (const std::bad_alloc&) {
      // Not bad input as such (another machine may hold it), but the user's to fix: say what ran out.
      fmt::print(stderr,
                 "bagnold {}: failed: out of memory (std::bad_alloc): the case needs more memory than this "
                 "machine could give; fewer particles (state.N, --N) need less\n",
                 name);
      return exit_failure;
    } catch (const std::exception& e) {
      fmt::print(stderr, "bagnold {}: failed: {}\n", name, bagnold::printable(e.what()));
      return exit_failure;
    }
  }
  fmt::print(stderr, "bagnold: unknown command '{}'\n\n{}", name, usage);
  return exit_bad_input;
}
