// bagnold run CASE.ini [--set section.key=value]... [--out DIR]: placeholder until an engine lands.
#include <fmt/format.h>

#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

int run(const Arguments& args) {
  po::options_description options("bagnold run CASE.ini [--set section.key=value]... [--out DIR]\n\n"
                                  "Runs one case through the engine named by engine.type.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "set", po::value<std::vector<std::string>>()->composing(), "override a case key: section.key=value")(
      "out", po::value<std::string>(), "results folder")("case", po::value<std::string>(), "the case file");
  po::positional_options_description positional;
  positional.add("case", 1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  fmt::print(stderr, "bagnold run: not built yet: the engines land with their own issues.\n");
  return exit_not_built;
}

} // namespace bagnold::cli
