#pragma once
// The `bagnold` subcommands. Each takes its own arguments (after the subcommand name) and returns the
// process exit status; bad input is reported by throwing bagnold::InputError.
#include <string>
#include <vector>

namespace bagnold::cli {

using Arguments = std::vector<std::string>;

// Exit statuses shared by all subcommands.
inline constexpr int exit_ok = 0;
inline constexpr int exit_failure = 1;   // a run that could not finish
inline constexpr int exit_bad_input = 2; // the user's input was rejected

int collide(const Arguments& args);
int run(const Arguments& args);
int study(const Arguments& args);
int bench(const Arguments& args);
int advise(const Arguments& args);

} // namespace bagnold::cli
