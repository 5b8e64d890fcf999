// bagnold advise: placeholder until the regime-map advice lands (study runner issue).
#include <cstdio>

#include "tools/commands.hpp"

namespace bagnold::cli {

int advise(const Arguments&) {
  std::fputs("bagnold advise: not built yet: it lands with the study runner and regime map.\n", stderr);
  return exit_not_built;
}

} // namespace bagnold::cli
