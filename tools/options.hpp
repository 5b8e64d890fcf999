#pragma once
// Command-line parsing shared by the subcommands.
#include <iostream>

#include <boost/program_options.hpp>

#include "tools/commands.hpp"

namespace bagnold::cli {

// Parses `args` against `options` (and positional names, if given); unknown options are errors.
inline boost::program_options::variables_map
parse_options(const Arguments& args, const boost::program_options::options_description& options,
              const boost::program_options::positional_options_description& positional = {}) {
  namespace po = boost::program_options;
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(options).positional(positional).run(), vm);
  po::notify(vm);
  return vm;
}

// Prints a subcommand's help text to stdout.
inline void print_help(const boost::program_options::options_description& options) { std::cout << options << "\n"; }

} // namespace bagnold::cli
