#pragma once
// One worker pool for the loops that run independent items on several threads
// (the optimiser's fitness evaluations, the nightly batch's trip analyses, the
// generator's trips).
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace ltd::util {

// Runs body(i, worker) for every i in [0, n) on min(threads, n) workers (at least
// one), worker 0 being the calling thread; returns when every worker is done. The
// workers claim indices in increasing order from one shared counter, so a worker
// that is done early takes the next index. worker_done(worker) runs on each
// worker's thread when it stops, however it stops (it must not throw). The first
// exception a body throws stops the claiming (bodies already running finish) and
// is rethrown once every worker has stopped. n == 0 runs nothing.
template <class Body, class Done>
void parallel_for(std::size_t n, std::size_t threads, Body&& body, Done&& worker_done) {
  if (n == 0) return;
  const std::size_t workers = std::max<std::size_t>(1, std::min(threads, n));
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](std::size_t w) {
    struct Finish {
      Done& done;
      std::size_t w;
      ~Finish() { done(w); }
    } finish{worker_done, w};
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        body(i, w);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(n);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

template <class Body>
void parallel_for(std::size_t n, std::size_t threads, Body&& body) {
  parallel_for(n, threads, std::forward<Body>(body), [](std::size_t) {});
}

}  // namespace ltd::util
