// bagnold run CASE.ini [--set section.key=value]... [--out DIR]
// The case is read, resolved and checked (case file and material) now; the engines that run it land
// with their own issues, so for now a valid case ends with a clear "not built yet" and exit status 3,
// and nothing is written.
#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/case_file.hpp"
#include "common/material.hpp"
#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

int run(const Arguments& args) {
  po::options_description options("bagnold run CASE.ini [--set section.key=value]... [--out DIR]\n\n"
                                  "Runs one case through the engine named by engine.type and writes its results\n"
                                  "folder (case.ini, summary.csv, timeseries.csv). Keys: docs/case-files.md.\n\n"
                                  "options");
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
  if (!vm.count("case")) throw InputError("no case file given: bagnold run CASE.ini [--set section.key=value]...");
  const auto overrides = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const Case c = read_case(vm["case"].as<std::string>(), overrides);
  check_case_can_run(c);
  const Material resolved(material_input(c));
  fmt::print(stderr,
             "bagnold run: the case is valid ({}D, N = {}, nu = {}, e = {}, realised e = {}{}), but the {} engine is "
             "not built yet: it lands with its own issue. Nothing was written.\n",
             c.state.D, c.state.N, *c.state.nu, *c.material.e, resolved.realised_restitution(),
             resolved.kstar() ? fmt::format(", k* = {}", *resolved.kstar()) : std::string(),
             to_string(c.engine.type));
  return exit_not_built;
}

} // namespace bagnold::cli
