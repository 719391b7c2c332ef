#pragma once
// The process's place in an MPI run (`mpirun -n K dtmr ...`, `srun --mpi=pmix dtmr ...`), for the
// job runner (common/job_runner.hpp). This header does not include mpi.h: only mpi_session.cpp
// does, and only in a build with DTMR_WITH_MPI. A process not started by an MPI launcher, or a
// build without MPI, is rank 0 of 1, and every function here is then a no-op.
#include <string>

namespace dtmr::mpi {

// Whether this build has MPI (the CMake option DTMR_WITH_MPI).
bool Built();

// Initializes MPI (thread level FUNNELED: only the main thread calls MPI) when the process was
// started by an MPI launcher and the build has MPI. Call once, first thing in main. Throws
// InputError when a launcher started several processes that cannot form one MPI run: a build
// without MPI, or `srun` without an MPI plugin (each process would do the whole run).
void Init(int* argc, char*** argv);

int Rank();  // 0 when MPI is not active
int Size();  // 1 when MPI is not active
bool IsRoot();
// The processes of this run on this machine (1 without MPI): the job runner's default thread
// count divides the machine's cores among them.
int LocalSize();

// The end of the process when it succeeded (or ended with a negative verdict): rank 0 releases
// the ranks that wait in the job runner for the run to end, then every rank finalizes MPI.
void Finalize();
// The end of the process after an error while other ranks may still work or wait: ends every
// rank of the run with `code` (MPI_Abort). Without MPI (or with one rank) it returns.
void Abort(int code);

namespace internal {

// Message passing between rank 0 and the others, for the job runner only.
enum Tag : int { kRequest = 1, kAssign, kResult, kFailure, kRelease };
struct Message {
  int source = -1;
  int tag = 0;
  std::string bytes;
};
// A blocking send (the job runner's messages to rank 0 are received as they come; rank 0's own
// messages are small).
void Send(int destination, int tag, const std::string& bytes);
// Receives one pending message, if any, without blocking.
bool Poll(Message* message);
// The job runner ran on this rank: rank 0's Finalize releases the other ranks.
void SetServing();

}  // namespace internal

}  // namespace dtmr::mpi
