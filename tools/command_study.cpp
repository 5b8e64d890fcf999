// bagnold study and bagnold bench: their engines and runner have not landed yet. They exist so that
// scripts and users meet a clear message (and a distinct exit status) rather than an unknown command.
#include <fmt/format.h>

#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
int not_built(const char* what, const char* issue) {
  fmt::print(stderr, "bagnold {}: not built yet: {} lands with its own issue ({}).\n", what, what, issue);
  return exit_not_built;
}
} // namespace

int study(const Arguments& args) {
  po::options_description options(
      "bagnold study regime-map [STUDY.ini] [--quick] [--jobs N] [--out DIR]\n\n"
      "Sweeps matched hard- and soft-particle cases over solid fraction and stiffness k* and draws\n"
      "the regime map. NOT BUILT YET: it needs both engines and the study runner.\n\noptions");
  options.add_options()("help,h", "show this help")("quick", "a small sweep for tests")(
      "jobs", po::value<int>(), "cases run at once")("out", po::value<std::string>(), "output folder")(
      "what", po::value<std::vector<std::string>>(), "study name and study file");
  po::positional_options_description positional;
  positional.add("what", -1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  return not_built("study", "the study runner and regime map");
}

int bench(const Arguments& args) {
  po::options_description options(
      "bagnold bench soft|hard [options]\n\n"
      "Throughput of an engine on a standard sheared case: particle-steps per second (soft) or\n"
      "collisions and events per second (hard). NOT BUILT YET: it needs the engines.\n\noptions");
  options.add_options()("help,h", "show this help")("engine", po::value<std::string>(), "soft | hard")(
      "N", po::value<long>(), "particles")("nu", po::value<double>(), "solid fraction")(
      "kstar", po::value<double>(), "stiffness k* (soft)")("steps", po::value<long>(), "time steps (soft)")(
      "e", po::value<double>(), "restitution (hard)")("shear", "impose Lees-Edwards shear (hard)");
  po::positional_options_description positional;
  positional.add("engine", 1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  return not_built("bench", "the soft- and hard-particle engine issues");
}

} // namespace bagnold::cli
