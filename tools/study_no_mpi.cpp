// A build without MPI: a study always runs in one process.
#include "tools/study_mpi.hpp"

#include <cstdio>
#include <cstdlib>

namespace bagnold::cli {

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;
void MpiSession::abort_all(int status) const {
  std::fflush(nullptr);
  std::exit(status);
}

} // namespace bagnold::cli
