#include "mpc/solve_pool.hpp"

#include <exception>

#include "common/throw.hpp"

namespace dtmr::mpc {

SolvePool::SolvePool(int threads) {
  DTMR_THROW_UNLESS(threads >= 1, "a solve pool needs at least one thread, got " << threads);
  workers_.reserve(threads - 1);
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { Work(); });
}

SolvePool::~SolvePool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void SolvePool::RunTasks() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (next_ < n_) {
    const int i = next_++;
    const Erased fn = fn_;
    void* const context = context_;
    ++running_;
    lock.unlock();
    try {
      fn(context, i);
    } catch (...) {
      lock.lock();
      if (!error_) error_ = std::current_exception();
      lock.unlock();
    }
    lock.lock();
    --running_;
  }
  if (running_ == 0) done_.notify_all();
}

void SolvePool::Work() {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    RunTasks();
  }
}

void SolvePool::RunErased(int n, Erased fn, void* context) {
  if (n <= 0) return;
  if (workers_.empty() || n == 1) {  // nothing to share: no locks, no wake-ups
    for (int i = 0; i < n; ++i) fn(context, i);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    context_ = context;
    n_ = n;
    next_ = 0;
    running_ = 0;
    error_ = nullptr;
    ++generation_;
  }
  wake_.notify_all();
  RunTasks();
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return next_ >= n_ && running_ == 0; });
    n_ = 0;
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace dtmr::mpc
