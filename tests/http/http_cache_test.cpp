// The response cache (LRU, bounded in entries and bytes, emptied on a new
// generation), the projection generation on reader connections (re-read when
// another connection commits) and the per-connection statement cache.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "service/http/api_util.h"
#include "service/http/context.h"
#include "service/store/store.h"

namespace fs = std::filesystem;
using ltd::http::ApiResponse;
using ltd::http::ResponseCache;

namespace {

ApiResponse body_of(const std::string& s) {
  ApiResponse r;
  r.body = s;
  return r;
}

// get_or_compute that counts the computations.
struct Probe {
  ResponseCache& cache;
  int computed = 0;
  std::string get(const std::string& gen, const std::string& key, std::size_t size = 8) {
    return cache
        .get_or_compute(gen, key,
                        [&] {
                          ++computed;
                          std::string b = key + ":" + std::to_string(computed);
                          b.resize(std::max(b.size(), size), '.');
                          return body_of(b);
                        })
        .body;
  }
};

TEST(ResponseCacheTest, EvictsTheLeastRecentlyUsedNotEverything) {
  ResponseCache cache(3);
  Probe p{cache};
  p.get("g", "a");
  p.get("g", "b");
  p.get("g", "c");
  EXPECT_EQ(p.computed, 3);
  p.get("g", "a");  // a is now the most recent; b the least
  EXPECT_EQ(p.computed, 3);
  p.get("g", "d");  // full: b goes
  EXPECT_EQ(p.computed, 4);
  EXPECT_EQ(cache.size(), 3u);
  p.get("g", "a");
  p.get("g", "c");
  p.get("g", "d");
  EXPECT_EQ(p.computed, 4) << "recent entries survive an insertion into a full cache";
  p.get("g", "b");
  EXPECT_EQ(p.computed, 5) << "the least recently used entry was evicted";
}

TEST(ResponseCacheTest, BoundedInBytes) {
  const std::size_t body = 10000;
  ResponseCache cache(1000, 3 * body + 2000);  // room for three such bodies
  Probe p{cache};
  for (const char* k : {"a", "b", "c", "d", "e"}) p.get("g", k, body);
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_LE(cache.bytes(), 3 * body + 2000);
  p.get("g", "e", body);
  p.get("g", "d", body);
  p.get("g", "c", body);
  EXPECT_EQ(p.computed, 5);
  p.get("g", "a", body);
  EXPECT_EQ(p.computed, 6);
  // A body over the whole budget is answered, never kept.
  ResponseCache tiny(10, 100);
  Probe q{tiny};
  q.get("g", "big", 1000);
  q.get("g", "big", 1000);
  EXPECT_EQ(q.computed, 2);
  EXPECT_EQ(tiny.size(), 0u);
}

TEST(ResponseCacheTest, NewGenerationRecomputes) {
  ResponseCache cache;
  Probe p{cache};
  EXPECT_EQ(p.get("1/1/1/0", "a", 0), "a:1");
  EXPECT_EQ(p.get("1/1/1/0", "a", 0), "a:1");
  EXPECT_EQ(p.get("2/1/1/0", "a", 0), "a:2") << "a scoring run changed the generation";
  EXPECT_EQ(p.get("2/1/1/0", "a", 0), "a:2");
  EXPECT_EQ(cache.size(), 1u);
}

TEST(ResponseCacheTest, ErrorsAndNon200AreNotKept) {
  ResponseCache cache;
  int n = 0;
  auto not_found = [&] {
    ++n;
    ApiResponse r = body_of("{}");
    r.status = 404;
    return r;
  };
  cache.get_or_compute("g", "x", not_found);
  cache.get_or_compute("g", "x", not_found);
  EXPECT_EQ(n, 2);
  EXPECT_THROW(cache.get_or_compute("g", "y", []() -> ApiResponse { throw std::runtime_error("x"); }),
               std::runtime_error);
  EXPECT_EQ(cache.size(), 0u);
}

TEST(ResponseCacheTest, ConcurrentRequestsForOneKeyComputeOnce) {
  ResponseCache cache;
  std::atomic<int> n{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 16; ++i)
    threads.emplace_back([&] {
      auto r = cache.get_or_compute("g", "k", [&] {
        ++n;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        return body_of("v");
      });
      EXPECT_EQ(r.body, "v");
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(n.load(), 1);
}

// Every caller gets the value of a read begun after its call (reads number
// themselves), and concurrent callers share reads.
TEST(GenerationWatchTest, EachCallerGetsAReadBegunAfterItsCall) {
  ltd::http::GenerationWatch watch;
  std::atomic<int> begun{0};
  auto read = [&] {
    const int n = ++begun;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    return std::to_string(n);
  };
  EXPECT_EQ(watch.fresh(read), "1");
  EXPECT_EQ(watch.fresh(read), "2");
  constexpr int kThreads = 16, kCalls = 200;
  std::atomic<int> stale{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < kCalls; ++i) {
        const int before = begun.load();
        const int got = std::stoi(watch.fresh(read));
        if (got <= before) ++stale;
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(stale.load(), 0);
  EXPECT_LT(begun.load(), 2 + kThreads * kCalls) << "concurrent callers share reads";
  EXPECT_GT(begun.load(), 2 + kCalls - 1);
}

TEST(GenerationWatchTest, AFailedReadIsTheCallersErrorAndOthersReadAgain) {
  ltd::http::GenerationWatch watch;
  EXPECT_THROW(watch.fresh([]() -> std::string { throw std::runtime_error("store gone"); }),
               std::runtime_error);
  EXPECT_EQ(watch.fresh([] { return std::string("3/1/7/0"); }), "3/1/7/0");
  // A value too long to share is still returned.
  const std::string longer(100, 'x');
  EXPECT_EQ(watch.fresh([&] { return longer; }), longer);
}

class GenerationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ltd_http_gen_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    { ltd::store::Store s((dir_ / "t.db").string()); }
    ctx_.db_path = (dir_ / "t.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A complete analysis run committed by another connection (as `ltdscore score`).
  void complete_run() {
    ltd::store::Connection w(ctx_.db_path);
    w.exec("INSERT INTO analysis_runs (kind, engine_version, parameter_hash, started_at, "
           "finished_at, status, options) VALUES ('score', 'test', '" +
           std::string(64, 'a') + "', '2026-01-01T00:00:00Z', '2026-01-01T00:00:01Z', "
           "'complete', '{}')");
  }
  std::string generation() {
    auto& db = ctx_.reader();
    ltd::http::ReadSnapshot snap(db);
    return ltd::http::projection_generation(db);
  }
  fs::path dir_;
  ltd::http::ApiContext ctx_;
  const ltd::store::Connection* store_ptr_ = nullptr;
};

TEST_F(GenerationTest, ReaderSeesACommitOfAnotherConnection) {
  ASSERT_NE(ltd::http::statement_cache(ctx_.reader()), nullptr);
  const std::string g0 = generation();
  EXPECT_EQ(g0, "0/0/0/0");
  EXPECT_EQ(generation(), g0);
  complete_run();
  const std::string g1 = generation();
  EXPECT_EQ(g1, "1/0/0/0");
  EXPECT_EQ(generation(), g1);
  complete_run();
  EXPECT_EQ(generation(), "2/0/0/0");
}

TEST_F(GenerationTest, FreshGenerationSeesEveryCommitBeforeTheCall) {
  EXPECT_EQ(ctx_.fresh_generation(), "0/0/0/0");
  complete_run();
  EXPECT_EQ(ctx_.fresh_generation(), "1/0/0/0");
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&] { EXPECT_EQ(ctx_.fresh_generation(), "1/0/0/0"); });
  for (auto& t : threads) t.join();
  complete_run();
  EXPECT_EQ(ctx_.fresh_generation(), "2/0/0/0");
}

TEST_F(GenerationTest, ACopyOfTheContextOnAnotherStoreReadsItsOwnStore) {
  EXPECT_EQ(ctx_.fresh_generation(), "0/0/0/0");
  complete_run();
  { ltd::store::Store s((dir_ / "other.db").string()); }
  ltd::http::ApiContext other = ctx_;  // shares the GenerationWatch
  other.db_path = (dir_ / "other.db").string();
  EXPECT_EQ(other.fresh_generation(), "0/0/0/0");
  EXPECT_EQ(ctx_.fresh_generation(), "1/0/0/0");
}

TEST_F(GenerationTest, SameValueOnAConnectionWithoutStatementCache) {
  ltd::store::Connection other(ctx_.db_path, true);
  EXPECT_EQ(ltd::http::statement_cache(other), nullptr);
  complete_run();
  EXPECT_EQ(ltd::http::projection_generation(other), "1/0/0/0");
  EXPECT_EQ(generation(), "1/0/0/0");
}

TEST_F(GenerationTest, EveryThreadHasItsOwnReader) {
  store_ptr_ = &ctx_.reader();
  const ltd::store::Connection* other = nullptr;
  std::thread([&] { other = &ctx_.reader(); }).join();
  EXPECT_NE(other, store_ptr_);
}

TEST_F(GenerationTest, NestedUseOfOneStatementPreparesASecond) {
  auto& db = ctx_.reader();
  ltd::http::ReadSnapshot snap(db);
  const std::string sql = "SELECT 1 UNION ALL SELECT 2";
  int rows = 0;
  ltd::store::Statement* cached = nullptr;
  {
    ltd::http::Prepared outer(db, sql);
    cached = &*outer;
    while (outer->step()) {
      ltd::http::Prepared inner(db, sql);
      EXPECT_NE(&*inner, cached);
      while (inner->step()) ++rows;
    }
  }
  EXPECT_EQ(rows, 4);
  // Reused afterwards, reset: all rows again.
  ltd::http::Prepared again(db, sql);
  EXPECT_EQ(&*again, cached);
  int n = 0;
  while (again->step()) ++n;
  EXPECT_EQ(n, 2);
}

}  // namespace
