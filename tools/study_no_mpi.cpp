// A build without MPI: a study always runs in one process.
#include "tools/study_mpi.hpp"

namespace bagnold::cli {

MpiSession::MpiSession() = default;
MpiSession::~MpiSession() = default;

} // namespace bagnold::cli
