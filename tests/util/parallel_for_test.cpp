// util/parallel_for.h: every index once, the workers it uses, the first error.
#include "util/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ltd::util {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  for (std::size_t threads : {1u, 2u, 3u, 8u}) {
    std::vector<std::atomic<int>> hits(1000);
    parallel_for(hits.size(), threads, [&](std::size_t i, std::size_t) { ++hits[i]; });
    for (std::size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i].load(), 1) << i;
  }
}

TEST(ParallelFor, UsesAtMostMinOfThreadsAndItemsWithWorkerZeroTheCaller) {
  std::mutex m;
  std::set<std::size_t> workers;
  std::set<std::thread::id> ids;
  std::vector<std::size_t> finished;
  const auto caller = std::this_thread::get_id();
  bool caller_is_zero = true;
  parallel_for(
      3, 8,
      [&](std::size_t, std::size_t w) {
        std::lock_guard<std::mutex> lock(m);
        workers.insert(w);
        ids.insert(std::this_thread::get_id());
        if (w == 0 && std::this_thread::get_id() != caller) caller_is_zero = false;
      },
      [&](std::size_t w) {
        std::lock_guard<std::mutex> lock(m);
        finished.push_back(w);
      });
  for (std::size_t w : workers) EXPECT_LT(w, 3u);
  EXPECT_LE(ids.size(), 3u);
  EXPECT_TRUE(caller_is_zero);
  // Each of the three workers reported its end once, whether it got an item or not.
  EXPECT_EQ(std::set<std::size_t>(finished.begin(), finished.end()),
            (std::set<std::size_t>{0, 1, 2}));
  EXPECT_EQ(finished.size(), 3u);
}

TEST(ParallelFor, NothingToDoRunsNothing) {
  int calls = 0, done = 0;
  parallel_for(0, 4, [&](std::size_t, std::size_t) { ++calls; }, [&](std::size_t) { ++done; });
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(done, 0);
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCaller) {
  std::vector<std::size_t> order;
  parallel_for(5, 1, [&](std::size_t i, std::size_t w) {
    EXPECT_EQ(w, 0u);
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
}

TEST(ParallelFor, FirstErrorStopsTheClaimingAndIsRethrownAfterAllStopped) {
  std::atomic<int> ran{0}, done{0};
  try {
    parallel_for(
        10000, 1,
        [&](std::size_t i, std::size_t) {
          ++ran;
          if (i == 3) throw std::runtime_error("item 3");
        },
        [&](std::size_t) { ++done; });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "item 3");
  }
  EXPECT_EQ(ran.load(), 4);  // one worker: items 0..3, none after the error
  EXPECT_EQ(done.load(), 1);

  ran = 0;
  done = 0;
  // Four workers, items of 1 ms: the error at item 0 stops them after a few.
  EXPECT_THROW(parallel_for(
                   1000, 4,
                   [&](std::size_t i, std::size_t) {
                     ++ran;
                     if (i == 0) throw std::invalid_argument("first");
                     std::this_thread::sleep_for(std::chrono::milliseconds(1));
                   },
                   [&](std::size_t) { ++done; }),
               std::invalid_argument);
  EXPECT_LT(ran.load(), 500);
  EXPECT_EQ(done.load(), 4);
}

}  // namespace
}  // namespace ltd::util
