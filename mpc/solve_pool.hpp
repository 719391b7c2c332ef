#pragma once
// A small persistent pool of threads that runs the tasks 0..n-1 of one call at once, the calling
// thread included (issue 13: the candidate MPCs of one recovery period solved in parallel). The
// tasks of a call must be independent (each touches only its own state): which thread runs which
// task is then irrelevant to the results, which are the same for every thread count. The workers
// sleep between calls (no spinning: the machine may be shared); a call allocates nothing.
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#include "common/class_semantics.hpp"

namespace dtmr::mpc {

class SolvePool {
 public:
  // `threads` >= 1 threads in all, the caller's included (1: every call runs in the caller).
  explicit SolvePool(int threads);
  ~SolvePool();
  DTMR_NO_COPY_NO_MOVE(SolvePool);

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs task(i) for i = 0..n-1 and returns when all have returned. `task` is any callable
  // taking an int; the first exception a task throws is rethrown here (after all have finished).
  template <typename Task>
  void Run(int n, Task&& task) {
    RunErased(n, &Call<std::remove_reference_t<Task>>, &task);
  }

 private:
  using Erased = void (*)(void*, int);
  template <typename T>
  static void Call(void* task, int i) {
    (*static_cast<T*>(task))(i);
  }
  void RunErased(int n, Erased fn, void* context);
  void Work();
  void RunTasks();  // takes tasks of the current call until none is left

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  // The current call, guarded by mutex_ (tasks are handed out under it: the tasks are long, a
  // lock per task is negligible).
  Erased fn_ = nullptr;
  void* context_ = nullptr;
  int n_ = 0, next_ = 0, running_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace dtmr::mpc
