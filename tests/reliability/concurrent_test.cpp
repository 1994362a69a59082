// Two ingest processes, a batch process and API clients (reads and uploads)
// on one store at once: every request is answered, nothing is lost or stored
// twice, and the final content equals a sequential clean run's.
#include <httplib.h>

#include <atomic>

#include "tests/e2e/loopback_server.h"
#include "tests/reliability/reliability_util.h"

namespace ltd::reltest {
namespace {

TEST(Reliability, ConcurrentIngestBatchAndApi) {
  testutil::TempDir dir;
  const auto a = write_inputs(dir.path() / "a", 5, 2, 40000, "a");
  const auto b = write_inputs(dir.path() / "b", 5, 2, 40000, "b");
  std::vector<std::string> uploads;  // through the API
  for (int i = 0; i < 4; ++i) {
    const fs::path p = dir.path() / ("u" + std::to_string(i) + ".csv");
    testutil::write_all(p, driver_variant("9" + std::to_string(100 + i)));
    uploads.push_back(p.string());
  }
  auto score = [](const std::string& db) {
    return testutil::run({LTDSCORE_BIN, "score", "--db", db, "-q", "--jobs", "2"});
  };
  // The clean run: everything one after the other.
  const std::string clean = dir.file("clean.db");
  for (const std::vector<std::string>* set :
       std::initializer_list<const std::vector<std::string>*>{&a, &b, &uploads}) {
    std::vector<std::string> argv = {LTDSCORE_BIN, "ingest"};
    argv.insert(argv.end(), set->begin(), set->end());
    argv.insert(argv.end(), {"--db", clean, "-q"});
    testutil::run(argv);
  }
  ASSERT_EQ(score(clean).exit_code, 0);
  const std::string want_events = events_digest(clean), want_analysis = analysis_digest(clean);

  const std::string db = dir.file("s.db");
  { store::Store s(db); }  // serve needs an existing store
  e2e::LoopbackServer server(db, nlohmann::json{{"anonymous_role", "analyst"}});
  std::atomic<bool> stop{false};
  std::atomic<int> answered{0}, bad{0};
  std::mutex bad_m;
  std::string bad_example;
  auto note_bad = [&](const std::string& what) {
    ++bad;
    std::lock_guard lk(bad_m);
    if (bad_example.empty()) bad_example = what;
  };
  std::vector<std::thread> readers;
  for (int t = 0; t < 3; ++t) {
    readers.emplace_back([&, t] {
      httplib::Client c("127.0.0.1", server.port());
      c.set_read_timeout(30, 0);
      const char* paths[] = {"/api/v1/health", "/api/v1/trips?limit=50", "/api/v1/drivers",
                             "/api/v1/quarantine", "/api/v1/scenes"};
      for (int i = 0; !stop; ++i) {
        const char* p = paths[(i + t) % 5];
        auto r = c.Get(p);
        if (!r)
          note_bad(std::string(p) + ": no answer (" + httplib::to_string(r.error()) + ")");
        else if (r->status != 200)
          note_bad(std::string(p) + ": " + std::to_string(r->status) + " " + r->body);
        else
          ++answered;
      }
    });
  }
  std::thread uploader([&] {
    httplib::Client c("127.0.0.1", server.port());
    c.set_read_timeout(60, 0);
    for (const auto& p : uploads) {
      auto r = c.Post("/api/v1/uploads?name=" + fs::path(p).filename().string(),
                      testutil::read_all(p), "application/octet-stream");
      if (!r || r->status != 201)
        note_bad("upload " + p + ": " + (r ? std::to_string(r->status) + " " + r->body : "none"));
      std::this_thread::sleep_for(Ms(50));
    }
  });
  auto ingest_of = [&](const std::vector<std::string>& set) {
    std::vector<std::string> argv = {LTDSCORE_BIN, "ingest"};
    argv.insert(argv.end(), set.begin(), set.end());
    argv.insert(argv.end(), {"--db", db, "-q"});
    return argv;
  };
  Child ia(ingest_of(a), dir.file("ia.out"), dir.file("ia.err"));
  Child ib(ingest_of(b), dir.file("ib.out"), dir.file("ib.err"));
  // Batches while the ingests run: each scores what is there (or is refused
  // while another holds the lock: exit 3 with that message, never a corruption).
  int batches = 0;
  while (!ia.finished() || !ib.finished()) {
    auto r = score(db);
    EXPECT_TRUE(r.exit_code == 0 || (r.exit_code == 3 && r.err.find("is running") != std::string::npos))
        << r.exit_code << " " << r.err;
    ++batches;
  }
  EXPECT_EQ(ia.wait(), 1) << testutil::read_all(dir.file("ia.err"));  // its rejected file
  EXPECT_EQ(ib.wait(), 1) << testutil::read_all(dir.file("ib.err"));
  uploader.join();
  ASSERT_EQ(score(db).exit_code, 0);  // the rest
  stop = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(bad.load(), 0) << bad_example;
  EXPECT_GT(answered.load(), 20);
  std::cout << "[   info   ] " << answered.load() << " API answers, " << batches
            << " batches during the ingests\n";
  expect_sound(db);
  EXPECT_EQ(events_digest(db), want_events);
  EXPECT_EQ(analysis_digest(db), want_analysis);
}

}  // namespace
}  // namespace ltd::reltest
