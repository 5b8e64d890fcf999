// The study transport over MPI: a barrier, and messages (bytes) from the ranks to rank 0. Only this
// thread calls MPI (MPI_THREAD_FUNNELED): the runner's worker threads never do.
#include "tools/study_mpi.hpp"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <mpi.h>

namespace bagnold::cli {

namespace {

constexpr int message_tag = 7;

// Started by mpirun (Open MPI, MPICH/Hydra or a PMIx launcher)? A plain `bagnold study` stays out of
// MPI altogether: singleton initialisation is slow and noisy on some machines.
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

} // namespace

MpiSession::MpiSession() {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) throw std::runtime_error("MPI does not provide MPI_THREAD_FUNNELED");
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  transport_ = std::make_unique<studies::StudyTransport>();
  transport_->rank = static_cast<std::size_t>(rank);
  transport_->size = static_cast<std::size_t>(size);
  transport_->barrier = [] { MPI_Barrier(MPI_COMM_WORLD); };
  transport_->send_to_root = [](const std::string& bytes) {
    MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, 0, message_tag, MPI_COMM_WORLD);
  };
  transport_->receive = [] {
    std::vector<std::string> messages;
    while (true) {
      int waiting = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, message_tag, MPI_COMM_WORLD, &waiting, &status);
      if (!waiting) return messages;
      int count = 0;
      MPI_Get_count(&status, MPI_CHAR, &count);
      std::string bytes(static_cast<std::size_t>(count), '\0');
      MPI_Recv(bytes.data(), count, MPI_CHAR, status.MPI_SOURCE, message_tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      messages.push_back(std::move(bytes));
    }
  };
}

MpiSession::~MpiSession() {
  if (transport_) MPI_Finalize();
}

void MpiSession::abort_all(int status) const {
  std::fflush(nullptr);
  if (transport_) MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

} // namespace bagnold::cli
