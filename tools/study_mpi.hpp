#pragma once
// One study spread over the processes of `mpirun -np K bagnold study ...` (built with
// -DBAGNOLD_WITH_MPI=ON). Without MPI, or when not started by mpirun, there is no transport and the
// study runs in this process alone.
#include <memory>

#include "studies/study_runner.hpp"

namespace bagnold::cli {

class MpiSession {
public:
  MpiSession();  // initialises MPI only when this process was started by an MPI launcher
  ~MpiSession(); // finalises it
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  // Null when the study runs alone.
  [[nodiscard]] const studies::StudyTransport* transport() const { return transport_.get(); }
  // Ends every rank with this exit status (MPI_Abort): an error that one rank meets (a folder locked by
  // another study, a table it cannot write) would otherwise leave the others waiting in a barrier or
  // running their share. Without MPI: exits this process.
  [[noreturn]] void abort_all(int status) const;

private:
  std::unique_ptr<studies::StudyTransport> transport_;
};

} // namespace bagnold::cli
