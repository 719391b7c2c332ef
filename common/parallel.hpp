#pragma once
// A parallel loop over independent jobs (training episodes, campaign episodes). Each index runs
// exactly once; results go wherever `body` writes them (by index), so callers merge in index order
// and their output does not depend on the number of threads.
#include <cstddef>
#include <functional>

namespace dtmr {

// Runs body(i) for i in [0, n) on `threads` workers (<= 0: the hardware concurrency). `progress`,
// if set, is called from the calling thread about every 100 ms and once at the end with the number
// of finished jobs. The first exception thrown by a job stops the remaining jobs and is rethrown.
void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& body,
                 const std::function<void(std::size_t done, std::size_t total)>& progress = {});

}  // namespace dtmr
