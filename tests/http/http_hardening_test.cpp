// The server against a hostile client, over real HTTP on loopback: bodies
// limited while they are read (chunked too) and refused from the headers
// before they are read, slow clients cut off and capped per address, wrong
// methods answered 405 with Allow, the auth scheme in any case, a form-encoded
// upload taken as the file.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "service/http/context.h"
#include "service/http/server.h"
#include "service/store/sqlite.h"
#include "service/store/store.h"

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kAnalystToken = "analyst-token-0123456789";
constexpr const char* kDriverToken = "driver-2034-token-abcdef";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Resident set of this process (the server runs in it), bytes.
std::size_t rss_bytes() {
  std::ifstream in("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

// A TCP connection to 127.0.0.1:port from source address `from` (all of
// 127/8 is loopback on Linux: distinct clients without a network).
int connect_from(const char* from, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in src{};
  src.sin_family = AF_INET;
  ::inet_pton(AF_INET, from, &src.sin_addr);
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &dst.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&dst), sizeof dst) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL);
    if (k <= 0) return false;
    p += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}
bool send_all(int fd, const std::string& s) { return send_all(fd, s.data(), s.size()); }

// Whatever the server sent within `ms` or until it closed.
std::string read_some(int fd, int ms) {
  std::string out;
  const auto end = Clock::now() + std::chrono::milliseconds(ms);
  for (;;) {
    const int left = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count());
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, left) <= 0) break;
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.find("\r\n\r\n") != std::string::npos && out.find("}") != std::string::npos) break;
  }
  return out;
}

int status_of(const std::string& response) {
  int status = 0;
  std::sscanf(response.c_str(), "HTTP/1.1 %d", &status);
  return status;
}

class HttpHardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ltd_http_hard_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "web");
    std::ofstream(dir_ / "web" / "index.html") << "<html>dashboard</html>";
    { ltd::store::Store s((dir_ / "t.db").string()); }
  }
  void TearDown() override {
    stop();
    fs::remove_all(dir_);
  }
  // Starts the server with these config keys (JSON, as `serve --config`).
  void start(json cfg, int threads = 64) {
    stop();
    cfg["tokens"] = {{{"name", "analyst"}, {"role", "analyst"}, {"token", kAnalystToken}},
                     {{"name", "d2034"}, {"role", "driver"}, {"driver_id", "2034"}, {"token", kDriverToken}}};
    ctx_ = std::make_unique<ltd::http::ApiContext>();
    ctx_->db_path = (dir_ / "t.db").string();
    ctx_->version = "test";
    ctx_->config = ltd::http::ServerConfig::from_json(cfg);
    ltd::http::ServerOptions so;
    so.port = 0;
    so.threads = threads;
    so.web_root = (dir_ / "web").string();
    so.access_log = false;
    server_ = std::make_unique<ltd::http::Server>(so, ctx_->config, ltd::http::build_router(*ctx_));
    port_ = server_->bind();
    thread_ = std::thread([this] { server_->run(); });
  }
  void stop() {
    if (!server_) return;
    server_->stop();
    thread_.join();
    server_.reset();
  }
  long long trips_stored() {
    ltd::store::Connection c((dir_ / "t.db").string(), /*read_only=*/true);
    auto st = c.prepare("SELECT count(*) FROM trips");
    st.step();
    return st.int64(0);
  }
  httplib::Headers analyst() { return {{"Authorization", std::string("Bearer ") + kAnalystToken}}; }

  fs::path dir_;
  std::unique_ptr<ltd::http::ApiContext> ctx_;
  std::unique_ptr<ltd::http::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

const std::string kFixture = std::string(LTD_SOURCE_DIR) + "/tests/fixtures/lkj/trip_utf8.csv";

// Sends `body` in chunks of `chunk` bytes (chunked transfer encoding).
std::string chunked(const std::string& body, std::size_t chunk) {
  std::string out;
  char head[32];
  for (std::size_t off = 0; off < body.size(); off += chunk) {
    const std::size_t n = std::min(chunk, body.size() - off);
    std::snprintf(head, sizeof head, "%zx\r\n", n);
    out += head + body.substr(off, n) + "\r\n";
  }
  return out + "0\r\n\r\n";
}

// Finding 1: a chunked upload without a token was read whole into memory
// before the 401 (~444 MB RSS for 300 MB). Now it is refused from its headers:
// the client may push 300 MB at loopback speed, the server's memory stays
// within 64 MiB of where it was and the answer is 401, in bounded time.
TEST_F(HttpHardeningTest, ChunkedUploadWithoutTokenIsRefusedBeforeItsBodyIsRead) {
  start({{"max_body_bytes", 1 << 20}});
  const std::size_t rss0 = rss_bytes();
  std::atomic<bool> done{false};
  std::atomic<std::size_t> rss_max{rss0};
  std::thread sampler([&] {
    while (!done) {
      rss_max = std::max(rss_max.load(), rss_bytes());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const auto t0 = Clock::now();
  const int fd = connect_from("127.0.0.1", port_);
  ASSERT_GE(fd, 0);
  std::string response;
  std::thread reader([&] { response = read_some(fd, 20000); });
  ASSERT_TRUE(send_all(fd, "POST /api/v1/uploads?name=x HTTP/1.1\r\nHost: t\r\n"
                           "Transfer-Encoding: chunked\r\n"
                           "Content-Type: application/octet-stream\r\n\r\n"));
  const std::string zeros(1 << 16, '\0');
  std::string chunk = "10000\r\n" + zeros + "\r\n";
  std::size_t sent = 0;
  while (sent < 300u * 1000 * 1000 && send_all(fd, chunk)) sent += zeros.size();
  if (sent >= 300u * 1000 * 1000) send_all(fd, "0\r\n\r\n");
  reader.join();
  ::close(fd);
  done = true;
  sampler.join();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(status_of(response), 401) << response.substr(0, 200);
  EXPECT_LT(rss_max.load() - rss0, 64u << 20) << "RSS grew by " << (rss_max.load() - rss0) / 1048576
                                              << " MiB while " << sent / 1048576 << " MiB were sent";
  EXPECT_LT(s, 15.0);
}

// An analyst's upload of `file` in chunks of `chunk` bytes; the raw answer.
std::string upload_chunked(int port, const std::string& file, std::size_t chunk) {
  const int fd = connect_from("127.0.0.1", port);
  if (fd < 0) return "";
  send_all(fd, std::string("POST /api/v1/uploads?name=trip_utf8.csv HTTP/1.1\r\nHost: t\r\n"
                           "Authorization: Bearer ") +
                   kAnalystToken +
                   "\r\nTransfer-Encoding: chunked\r\nContent-Type: application/octet-stream\r\n\r\n" +
                   chunked(file, chunk));
  const std::string r = read_some(fd, 10000);
  ::close(fd);
  return r;
}

// httplib buffered a request line without a newline whole, before any
// handler: "GET /" and 200 MiB of 'a' grew the server by 200 MB. A head over
// 32 KiB is 431 now, on a new connection and on one kept alive after a
// request, and the memory stays flat.
TEST_F(HttpHardeningTest, EndlessRequestLineIs431AndBuffersNothing) {
  start(json::object());
  const std::size_t rss0 = rss_bytes();
  for (bool after_a_request : {false, true}) {
    const int fd = connect_from("127.0.0.1", port_);
    ASSERT_GE(fd, 0);
    if (after_a_request) {
      send_all(fd, "GET /api/v1/health HTTP/1.1\r\nHost: t\r\n\r\n");
      EXPECT_EQ(status_of(read_some(fd, 3000)), 200);
    }
    std::string r;
    std::thread reader([&] { r = read_some(fd, 10000); });
    send_all(fd, "GET /");
    const std::string junk(1 << 20, 'a');
    for (int i = 0; i < 64 && send_all(fd, junk); ++i) {
    }
    reader.join();
    ::close(fd);
    EXPECT_EQ(status_of(r), 431) << after_a_request << ": " << r.substr(0, 200);
  }
  EXPECT_LT(rss_bytes() - std::min(rss0, rss_bytes()), 32u << 20);
}

// Finding 1, with a token: a chunked body over max_body_bytes was taken whole
// (the limit looked at Content-Length only) and ingested. Now 413, nothing
// stored; the same file within the limit, chunked, is ingested.
TEST_F(HttpHardeningTest, ChunkedUploadOverTheLimitIs413AndStoresNothing) {
  const std::string file = read_text(kFixture);
  ASSERT_GT(file.size(), 4096u);
  start({{"max_body_bytes", 4096}});
  for (std::size_t chunk : {std::size_t(1000), std::size_t(1) << 16}) {
    const std::string r = upload_chunked(port_, file, chunk);
    EXPECT_EQ(status_of(r), 413) << r.substr(0, 300);
    EXPECT_NE(r.find("PayloadTooLarge"), std::string::npos);
  }
  EXPECT_EQ(trips_stored(), 0);

  start({{"max_body_bytes", 1 << 20}});
  const std::string r = upload_chunked(port_, file, 1000);
  EXPECT_EQ(status_of(r), 201) << r.substr(0, 300);
  EXPECT_EQ(trips_stored(), 1);
}

// Finding 1: a driver token may not upload; it is told so before the body.
TEST_F(HttpHardeningTest, ForbiddenUploadIsAnsweredFromTheHeaders) {
  start({{"max_body_bytes", 1 << 20}});
  const int fd = connect_from("127.0.0.1", port_);
  ASSERT_GE(fd, 0);
  // Announces 100 MB and sends none of it: the answer must not wait for it.
  send_all(fd, std::string("POST /api/v1/uploads?name=x HTTP/1.1\r\nHost: t\r\nAuthorization: Bearer ") +
                   kDriverToken + "\r\nContent-Length: 100000000\r\n\r\n");
  const auto t0 = Clock::now();
  const std::string r = read_some(fd, 3000);
  ::close(fd);
  EXPECT_EQ(status_of(r), 403) << r;
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 1.0);
}

// Finding 2 (slowloris): 64 clients trickling header lines held every worker
// thread (no header deadline), and /health timed out. Now a client address
// gets max_connections_per_client connections (more are answered 429 at
// once) and a connection without its headers after header_timeout_s is
// closed: /health from another client answers within 1 s throughout, and
// every slow connection is closed within the deadline plus the watcher's tick.
TEST_F(HttpHardeningTest, SlowClientsTricklingHeadersDoNotStarveHealth) {
  start({{"header_timeout_s", 2}, {"max_connections_per_client", 8}}, 64);
  std::vector<int> slow;
  for (int i = 0; i < 64; ++i) {
    const int fd = connect_from("127.0.0.2", port_);
    ASSERT_GE(fd, 0);
    send_all(fd, "GET /api/v1/health HTTP/1.1\r\nHost: t\r\n");
    slow.push_back(fd);
  }
  const auto t0 = Clock::now();
  std::vector<Clock::time_point> closed_at(slow.size());
  std::vector<bool> closed(slow.size(), false);
  std::atomic<bool> stop_trickle{false};
  std::thread trickle([&] {
    while (!stop_trickle && Clock::now() - t0 < std::chrono::seconds(6)) {
      for (std::size_t i = 0; i < slow.size(); ++i) {
        if (closed[i]) continue;
        pollfd p{slow[i], POLLIN, 0};
        char buf[512];
        if (::poll(&p, 1, 0) > 0 && ::recv(slow[i], buf, sizeof buf, MSG_DONTWAIT) <= 0) {
          closed[i] = true;
          closed_at[i] = Clock::now();
          continue;
        }
        if (!send_all(slow[i], "X-Slow: 1\r\n")) {
          closed[i] = true;
          closed_at[i] = Clock::now();
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });
  int answered = 0;
  double worst_s = 0;
  while (Clock::now() - t0 < std::chrono::seconds(4)) {
    httplib::Client c("127.0.0.1", port_);
    c.set_connection_timeout(1, 0);
    c.set_read_timeout(1, 0);
    const auto q0 = Clock::now();
    auto r = c.Get("/api/v1/health");
    const double s = std::chrono::duration<double>(Clock::now() - q0).count();
    worst_s = std::max(worst_s, s);
    if (r && r->status == 200) ++answered;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  stop_trickle = true;
  trickle.join();
  EXPECT_GE(answered, 8);
  EXPECT_LT(worst_s, 1.0);
  int cut = 0;
  for (std::size_t i = 0; i < slow.size(); ++i) {
    if (closed[i]) {
      ++cut;
      EXPECT_LT(std::chrono::duration<double>(closed_at[i] - t0).count(), 2.0 + 1.0) << i;
    }
    ::close(slow[i]);
  }
  EXPECT_EQ(cut, 64) << "slow connections the server closed";
}

// A client slow in sending its body is cut off after body_timeout_s.
TEST_F(HttpHardeningTest, SlowBodyIsCutOffAtTheBodyDeadline) {
  start({{"body_timeout_s", 1}, {"max_body_bytes", 1 << 20}});
  const int fd = connect_from("127.0.0.1", port_);
  ASSERT_GE(fd, 0);
  send_all(fd, std::string("POST /api/v1/uploads?name=x HTTP/1.1\r\nHost: t\r\nAuthorization: Bearer ") +
                   kAnalystToken + "\r\nContent-Length: 1000\r\n\r\n");
  const auto t0 = Clock::now();
  bool open = true;
  while (open && Clock::now() - t0 < std::chrono::seconds(5)) {
    open = send_all(fd, "x");
    pollfd p{fd, POLLIN, 0};
    char buf[512];
    if (::poll(&p, 1, 200) > 0 && ::recv(fd, buf, sizeof buf, 0) <= 0) open = false;
  }
  ::close(fd);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_FALSE(open);
  EXPECT_LT(s, 2.5);
}

// Finding 9: PUT was 400 and DELETE 404; both are 405 with Allow now.
TEST_F(HttpHardeningTest, WrongMethodsAre405WithAllow) {
  start(json::object());
  httplib::Client c("127.0.0.1", port_);
  auto expect_405 = [](const httplib::Result& r, const char* allow, const char* what) {
    ASSERT_TRUE(r) << what;
    EXPECT_EQ(r->status, 405) << what;
    EXPECT_EQ(r->get_header_value("Allow"), allow) << what;
  };
  expect_405(c.Put("/api/v1/health", analyst(), "", "application/json"), "GET, HEAD", "PUT health");
  expect_405(c.Delete("/api/v1/uploads", analyst()), "POST", "DELETE uploads");
  expect_405(c.Get("/api/v1/uploads", analyst()), "POST", "GET uploads");
  expect_405(c.Delete("/api/v1/rescore", analyst()), "GET, HEAD, POST", "DELETE rescore");
  auto post_static = c.Post("/index.html", "x", "text/plain");
  expect_405(post_static, "GET, HEAD", "POST a static file");
  ASSERT_TRUE(post_static);
  EXPECT_EQ(json::parse(post_static->body)["code"], "MethodNotAllowed");
}

// A POST with neither Content-Length nor Transfer-Encoding has no body (RFC
// 9112 6.3), as `curl -X POST` sends it: httplib read it until the client
// closed. Answered at once now, and the connection stays usable.
TEST_F(HttpHardeningTest, PostWithoutLengthHasNoBody) {
  start(json::object());
  const int fd = connect_from("127.0.0.1", port_);
  ASSERT_GE(fd, 0);
  const std::string req = std::string("POST /api/v1/uploads?name=x HTTP/1.1\r\nHost: t\r\nAuthorization: Bearer ") +
                          kAnalystToken + "\r\n\r\n";
  for (int i = 0; i < 2; ++i) {
    send_all(fd, req);
    const auto t0 = Clock::now();
    const std::string r = read_some(fd, 3000);
    EXPECT_EQ(status_of(r), 400) << r;
    EXPECT_NE(r.find("empty upload"), std::string::npos) << r;
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 1.0);
  }
  ::close(fd);
}

// Finding 9: the auth scheme is case-insensitive (RFC 9110 11.1).
TEST_F(HttpHardeningTest, LowercaseBearerSchemeIsAccepted) {
  start(json::object());
  httplib::Client c("127.0.0.1", port_);
  for (const char* scheme : {"bearer ", "BEARER ", "Bearer  "}) {
    auto r = c.Get("/api/v1/rescore", {{"Authorization", std::string(scheme) + kAnalystToken}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << scheme;
  }
  auto basic = c.Get("/api/v1/rescore", {{"Authorization", std::string("Basic ") + kAnalystToken}});
  ASSERT_TRUE(basic);
  EXPECT_EQ(basic->status, 401);
}

// Finding 9: `curl --data-binary @file` sends application/x-www-form-urlencoded;
// over 8 KB httplib answered 413 "over the configured limit" although the
// limit was 64 MiB. The upload takes the body as the file whatever its type
// (a multipart form is refused with 415 saying what to send).
TEST_F(HttpHardeningTest, FormEncodedUploadOver8KBIsTheFile) {
  start({{"max_body_bytes", 1 << 20}});
  std::string file = read_text(kFixture);
  const std::string good = file;
  while (file.size() < 9000) file += "\n";  // blank lines at the end: still the same trip
  httplib::Client c("127.0.0.1", port_);
  auto r = c.Post("/api/v1/uploads?name=trip_utf8.csv", analyst(), file,
                  "application/x-www-form-urlencoded");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  EXPECT_EQ(trips_stored(), 1);
  auto m = c.Post("/api/v1/uploads?name=trip_utf8.csv", analyst(), good,
                  "multipart/form-data; boundary=xyz");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 415) << m->body;
  EXPECT_NE(json::parse(m->body)["message"].get<std::string>().find("application/octet-stream"),
            std::string::npos);
}

}  // namespace
