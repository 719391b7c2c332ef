// The only translation unit that includes mpi.h (and only with DTMR_WITH_MPI).
#include "common/mpi_session.hpp"

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <string>

#include "common/input_error.hpp"
#include "common/throw.hpp"

#ifdef DTMR_WITH_MPI
#include <mpi.h>
#endif

namespace dtmr::mpi {
namespace {

int rank = 0, size = 1, local_size = 1;

// The number of processes an MPI launcher says it started (0: not started by one).
long LauncherSize() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* v = std::getenv(name)) return std::strtol(v, nullptr, 10);
  }
  if (std::getenv("PMIX_RANK")) return 1;  // a PMIx launch; MPI_Init learns the size
  return 0;
}

// The tasks of a Slurm job step (srun), 0 outside one.
long SlurmStepTasks() {
  const char* v = std::getenv("SLURM_STEP_NUM_TASKS");
  return v ? std::strtol(v, nullptr, 10) : 0;
}

}  // namespace

#ifdef DTMR_WITH_MPI

namespace {
bool active = false;   // MPI_Init was called, MPI_Finalize not yet
bool serving = false;  // the job runner ran: rank 0 releases the others at the end
}  // namespace

bool Built() {
  return true;
}

void Init(int* argc, char*** argv) {
  if (active) return;
  const long launched = LauncherSize();
  if (launched <= 0) {
    if (SlurmStepTasks() > 1) {
      throw InputError("", 0, "",
                       "srun started " + std::to_string(SlurmStepTasks()) +
                           " tasks that are not one MPI run (each would do the whole run): use "
                           "srun --mpi=pmix (see docs/scale-out.md)");
    }
    return;
  }
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  active = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, &local_size);
  MPI_Comm_free(&local);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    active = false;
    throw InputError("", 0, "",
                     "the MPI library does not support threads (MPI_THREAD_FUNNELED); dtmr's jobs "
                     "run on threads within each rank");
  }
}

void Finalize() {
  if (!active) return;
  if (rank == 0 && serving) {
    for (int r = 1; r < size; ++r) internal::Send(r, internal::kRelease, "");
  }
  MPI_Finalize();
  active = false;
}

void Abort(int code) {
  if (active && size > 1) MPI_Abort(MPI_COMM_WORLD, code);
}

namespace internal {

void Send(int destination, int tag, const std::string& bytes) {
  DTMR_THROW_UNLESS(bytes.size() < static_cast<std::size_t>(INT_MAX),
                    "a message of " << bytes.size() << " bytes (MPI counts are int)");
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, destination, tag,
           MPI_COMM_WORLD);
}

bool Poll(Message* message) {
  int flag = 0;
  MPI_Status status;
  MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  message->source = status.MPI_SOURCE;
  message->tag = status.MPI_TAG;
  message->bytes.assign(static_cast<std::size_t>(count), '\0');
  MPI_Recv(message->bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG,
           MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return true;
}

void SetServing() {
  serving = true;
}

}  // namespace internal

#else  // a build without MPI: one process

bool Built() {
  return false;
}

void Init(int*, char***) {
  const long launched = std::max(LauncherSize(), SlurmStepTasks());
  if (launched > 1) {
    throw InputError("", 0, "",
                     "started as one of " + std::to_string(launched) +
                         " MPI processes, but this dtmr was built without MPI (DTMR_WITH_MPI=OFF): "
                         "each process would do the whole run; run it without mpirun/srun, or "
                         "rebuild with libopenmpi-dev installed");
  }
}

void Finalize() {}
void Abort(int) {}

namespace internal {
void Send(int, int, const std::string&) {
  DTMR_THROW_UNLESS(false, "mpi::internal::Send in a build without MPI");
}
bool Poll(Message*) {
  return false;
}
void SetServing() {}
}  // namespace internal

#endif

int Rank() {
  return rank;
}
int Size() {
  return size;
}
bool IsRoot() {
  return rank == 0;
}
int LocalSize() {
  return local_size;
}

}  // namespace dtmr::mpi
