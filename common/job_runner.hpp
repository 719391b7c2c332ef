#pragma once
// One job-distribution layer for the commands whose work is a list of independent jobs (`dtmr
// train`'s episodes, `certify`'s controller-failure pairs, `audit`'s episodes, `campaign`'s
// cells). A job is a function of its index alone that returns its result as bytes
// (common/byte_stream.hpp); the caller merges the results in job order, so that its outputs are
// the same bytes whatever ran the jobs:
//   - one process: the jobs run on its threads;
//   - an MPI run (`mpirun -n K`, `srun --mpi=pmix`, common/mpi_session.hpp): rank 0 hands out job
//     indices one at a time to whichever thread of whichever rank is idle (jobs differ in length
//     by 10x: a static split would wait for the slowest share), every rank runs its jobs on its
//     own threads, and the results are sent to rank 0, which alone returns from RunJobList. The
//     other ranks do not return: once the job list is done they wait for rank 0 to finish the
//     command (mpi::Finalize) and exit 0. Hence a command calls RunJobList at most once, after
//     every check of its input and before it writes any output.
//   - a record (JobRecordOptions): rank 0 writes the finished results to OUT/.dtmr-jobs/ in
//     batches, each file atomically (common/atomic_file.hpp), every few seconds and when a job
//     fails; a run started again with `resume` reads them and runs only the jobs not recorded.
//     The command removes the record (RemoveJobRecord) once its outputs are written.
// A job that throws ends the run: no further job is handed out, the results already finished are
// recorded, and rank 0 throws an error that names the job (its index and `describe(index)`) and
// the rank. An InputError stays an InputError (exit code 2), anything else is a
// std::runtime_error.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace dtmr {

// Where finished jobs are recorded, and whether a record found there is continued.
struct JobRecordOptions {
  std::filesystem::path dir;  // the output directory; empty: nothing recorded
  bool resume = false;        // continue the record in `dir`; without it a record there is refused
  // What the jobs' results depend on (scenario and model digests, counts, seeds, ...), written
  // into the record: a record of another run is refused instead of being merged.
  std::string run_id;
};

struct JobListOptions {
  std::string name = "jobs";  // in messages: "campaign: job 17 of 48 (...) failed"
  int threads = 0;            // per process; 0: DefaultJobThreads()
  JobRecordOptions record;
  // Job i in words ("failure s30, policy full-knn, seed index 3"), for the message of a failure.
  std::function<std::string(std::size_t)> describe;
  // Rank 0, from the calling thread, about every 0.1 s and once at the end: jobs done (those read
  // from the record included) and the total.
  std::function<void(std::size_t done, std::size_t total)> progress;
  double record_interval = 5.0;  // seconds between two batches of the record
  bool IsValid(std::string* why) const;
};

// Runs job(i) once for every i in [0, n) and returns the results in job order (rank 0; the other
// ranks of an MPI run exit inside, see above). Every rank must call it with the same n and run
// id. Throws InputError for a record that cannot be continued (one found without `resume`,
// another run's, a corrupt file: each named) before any job runs.
std::vector<std::string> RunJobList(std::size_t n,
                                    const std::function<std::string(std::size_t)>& job,
                                    const JobListOptions& options);

// The record directory of an output directory (OUT/.dtmr-jobs).
std::filesystem::path JobRecordDirectory(const std::filesystem::path& out);

// Removes the record once the outputs built from it are written (rank 0 only; a no-op without a
// record directory).
void RemoveJobRecord(const JobRecordOptions& record);

// The default thread count of a process: the cores it may run on (its CPU affinity, which
// mpirun's binding and Slurm's cgroups restrict), and when they are all the machine's, the
// machine's cores divided among the run's processes on this machine.
int DefaultJobThreads();

// At the end of a run over several ranks, rank 0 prints one line on stderr with the jobs each rank
// ran ("[campaign] 48 jobs over 3 ranks: 17, 15, 16"); `dtmr --quiet` turns it off.
void SetJobReports(bool on);

// Test hooks, read from the environment by RunJobList (documented in docs/scale-out.md):
//   DTMR_TEST_FAIL_JOB=i        job i throws instead of running;
//   DTMR_TEST_KILL_AFTER_JOBS=K rank 0 records its results and kills itself (SIGKILL) once K
//                               jobs have finished in this run: an interrupted run to resume;
//   DTMR_TEST_JOB_DELAY_MS=t    every job sleeps t ms first: tiny test jobs then take long
//                               enough for every rank of a test run to get some.

}  // namespace dtmr
