// The only translation unit that includes httplib.h.
#include "service/http/server.h"

#include <httplib.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <condition_variable>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string_view>
#include <thread>
#include <unordered_map>

namespace ltd::http {
namespace fs = std::filesystem;

namespace {
std::string mime_type(const fs::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  // Debian's cpp-httplib brotli-compresses (quality 11) every response whose
  // type it deems compressible, on every request: 30 s for echarts.min.js.
  // application/x-javascript is a JavaScript MIME type for browsers (HTML
  // spec) that httplib does not compress.
  if (ext == ".js" || ext == ".mjs") return "application/x-javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".woff2") return "font/woff2";
  if (ext == ".map") return "application/json; charset=utf-8";
  return "application/octet-stream";
}

// Debian's cpp-httplib is a compiled library built with a listen backlog of 5
// (CPPHTTPLIB_LISTEN_BACKLOG, not settable from here): 64 clients connecting
// at once overflow it, and the dropped SYNs are retried after 1 s and 3 s (the
// p99 of every endpoint, static files too, was ~0.5-1 s in bench/http_bench.sh).
// Linux lets a listening socket listen() again with a larger backlog: find ours
// (a listening TCP socket bound to `port`) among this process's descriptors.
void enlarge_listen_backlog(int port) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/fd", ec)) {
    int fd = -1;
    try {
      fd = std::stoi(e.path().filename().string());
    } catch (...) {
      continue;
    }
    int listening = 0;
    socklen_t len = sizeof listening;
    if (getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &listening, &len) != 0 || !listening) continue;
    sockaddr_storage addr{};
    socklen_t alen = sizeof addr;
    if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &alen) != 0) continue;
    int bound = -1;
    if (addr.ss_family == AF_INET) bound = ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
    if (addr.ss_family == AF_INET6) bound = ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port);
    if (bound == port) ::listen(fd, SOMAXCONN);
  }
}

void send(httplib::Response& res, ApiResponse&& a) {
  res.status = a.status;
  for (const auto& [k, v] : a.headers) res.set_header(k, v);
  // What set_content does, without copying the body once more.
  res.body = std::move(a.body);
  res.set_header("Content-Type", a.content_type);
}

// The identity of a file's content as far as stat tells: any write, rename
// over it or symlink change gives another value (mtime has ns resolution).
struct FileStamp {
  dev_t dev = 0;
  ino_t ino = 0;
  off_t size = -1;
  std::int64_t mtime_ns = -1;
  bool operator==(const FileStamp&) const = default;
};
FileStamp stamp_of(const struct stat& st) {
  return {st.st_dev, st.st_ino, st.st_size,
          static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

// Whole-file read through a descriptor; the stamp is taken before reading.
bool read_file(const fs::path& p, std::string& out, FileStamp& stamp) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st {};
  bool ok = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  if (ok) {
    stamp = stamp_of(st);
    out.clear();
    out.reserve(static_cast<std::size_t>(st.st_size));
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) ok = false;
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  return ok;
}

// ---------------------------------------------------------------------------
// Slow clients. httplib serves a connection on one pool thread from accept to
// close, and its only time limit is per recv() (5 s): a client sending one
// header line every 3 s held a thread for ever, and 20 of them starved the
// server. The guard gives every connection a deadline for the phase it is in
// (headers, body, the response) and a watcher thread shuts down the socket of
// a connection past it, which ends the blocked recv() and frees the thread; it
// also caps the connections per client address.
using Clock = std::chrono::steady_clock;

std::int64_t ticks(Clock::time_point t) { return t.time_since_epoch().count(); }
constexpr std::int64_t kNoDeadline = INT64_MAX;

struct Conn {
  int fd = -1;        // httplib's descriptor of the socket (only its own worker may touch it)
  int watch_fd = -1;  // a dup of the socket: shutdown() through it can never hit a reused number
  ino_t ino = 0;
  std::string client;  // peer address
  std::atomic<std::int64_t> deadline{kNoDeadline};  // Clock ticks; written by the worker
  bool refused = false;                              // over the per-client cap
  bool closing = false;  // answered with send_and_close: no further request
  // The worker thread's own bookkeeping.
  Clock::time_point request_end{}, paused_at{};
};

thread_local Conn* t_conn = nullptr;  // the connection this pool thread serves

class ConnectionGuard {
 public:
  explicit ConnectionGuard(const ServerConfig& c)
      : header_(std::chrono::seconds(c.header_timeout_s)),
        body_(std::chrono::seconds(c.body_timeout_s)),
        request_(std::chrono::seconds(c.request_timeout_s)),
        per_client_cap_(c.max_connections_per_client) {}
  ~ConnectionGuard() { stop(); }

  void start(int port) {
    port_ = port;
    watcher_ = std::thread([this] { watch(); });
  }
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    if (watcher_.joinable()) watcher_.join();
  }

  // On the accepting thread, right after accept(): finds the new socket (the
  // only connected socket on our port not known yet), registers it with the
  // header deadline running, and answers 429 and closes it when its client
  // already has max_connections_per_client connections. nullptr if not found.
  std::shared_ptr<Conn> adopt() {
    std::lock_guard<std::mutex> lock(mu_);
    int misses = 0;
    for (int fd = 0; misses < 1024 && fd < (1 << 20); ++fd) {
      struct stat st {};
      if (::fstat(fd, &st) != 0) {
        ++misses;
        continue;
      }
      misses = 0;
      if (!S_ISSOCK(st.st_mode) || conns_.count(st.st_ino)) continue;
      int listening = 1;
      socklen_t len = sizeof listening;
      sockaddr_storage local{}, peer{};
      socklen_t llen = sizeof local, plen = sizeof peer;
      if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &listening, &len) != 0 || listening ||
          ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &llen) != 0 ||
          port_of(local) != port_ ||
          ::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &plen) != 0)
        continue;
      auto c = std::make_shared<Conn>();
      c->fd = fd;
      c->watch_fd = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
      if (c->watch_fd < 0) return nullptr;
      c->ino = st.st_ino;
      c->client = address_of(peer);
      const Clock::time_point now = Clock::now();
      c->request_end = now + request_;
      c->deadline = ticks(now + header_);
      conns_.emplace(c->ino, c);
      if (++per_client_[c->client] > per_client_cap_) {
        c->refused = true;
        const std::string body = nlohmann::json{
            {"code", "TooManyConnections"},
            {"message", "more than " + std::to_string(per_client_cap_) +
                            " connections from this client"}}.dump();
        const std::string msg = "HTTP/1.1 429 Too Many Requests\r\nContent-Type: application/json"
                                "\r\nConnection: close\r\nContent-Length: " +
                                std::to_string(body.size()) + "\r\n\r\n" + body;
        (void)!::send(c->watch_fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        ::shutdown(c->watch_fd, SHUT_RDWR);
      }
      return c;
    }
    return nullptr;
  }
  // After the connection's socket is closed.
  void release(const std::shared_ptr<Conn>& c) {
    std::lock_guard<std::mutex> lock(mu_);
    conns_.erase(c->ino);
    if (--per_client_[c->client] <= 0) per_client_.erase(c->client);
    ::close(c->watch_fd);
  }

  // Phases of the current request, on the connection's own thread.
  void ready_for_request() {  // waiting for (the next) request line and headers
    if (!t_conn) return;
    const Clock::time_point now = Clock::now();
    t_conn->request_end = now + request_;
    t_conn->deadline = ticks(now + header_);
  }
  void reading_body() {
    if (!t_conn) return;
    t_conn->deadline = ticks(std::min(Clock::now() + body_, t_conn->request_end));
  }
  void serving() {  // our own work: not the client's time
    if (!t_conn) return;
    t_conn->paused_at = Clock::now();
    t_conn->deadline = kNoDeadline;
  }
  void responding() {  // the response goes out within what is left of the request's time
    if (!t_conn || t_conn->deadline != kNoDeadline) return;
    t_conn->request_end += Clock::now() - t_conn->paused_at;
    t_conn->deadline = ticks(t_conn->request_end);
  }
  std::uint64_t closed_slow() const { return closed_slow_.load(); }

 private:
  static int port_of(const sockaddr_storage& a) {
    if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(&a)->sin_port);
    if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&a)->sin6_port);
    return -1;
  }
  static std::string address_of(const sockaddr_storage& a) {
    char buf[INET6_ADDRSTRLEN] = {};
    if (a.ss_family == AF_INET)
      ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(&a)->sin_addr, buf, sizeof buf);
    if (a.ss_family == AF_INET6)
      ::inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(&a)->sin6_addr, buf, sizeof buf);
    return buf;
  }
  void watch() {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stopping_) {
      cv_.wait_for(lock, std::chrono::milliseconds(100));
      const std::int64_t now = ticks(Clock::now());
      for (auto& [ino, c] : conns_) {
        if (c->deadline.load() > now) continue;
        c->deadline = kNoDeadline;  // once
        ::shutdown(c->watch_fd, SHUT_RDWR);
        closed_slow_.fetch_add(1);
      }
    }
  }

  const Clock::duration header_, body_, request_;
  const int per_client_cap_;
  int port_ = -1;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::unordered_map<ino_t, std::shared_ptr<Conn>> conns_;
  std::unordered_map<std::string, int> per_client_;
  std::atomic<std::uint64_t> closed_slow_{0};
  std::thread watcher_;
};

// httplib reads a request line and header lines with no bound on a line:
// "GET /" followed by endless bytes without a newline was buffered whole
// (200 MiB sent, the server's RSS 200 MB more). Before httplib reads a
// request, the gate waits, peeking, until the kernel holds the request's
// complete head (up to the blank line); kMaxHead bytes without one are
// answered 431 and the connection is closed.
constexpr std::size_t kMaxHead = 32 * 1024;
constexpr int kKeepAliveS = 5;  // an idle kept-alive connection is closed after this
enum class Head { kReady, kGone, kTooLarge, kTimeout };

Head wait_for_head(int fd, Clock::time_point until) {
  static thread_local std::unique_ptr<char[]> buf(new char[kMaxHead]);
  for (;;) {
    const ssize_t n = ::recv(fd, buf.get(), kMaxHead, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0) return Head::kGone;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return Head::kGone;
    if (n > 0) {
      const std::string_view seen(buf.get(), static_cast<std::size_t>(n));
      if (seen.find("\r\n\r\n") != std::string_view::npos ||
          seen.find("\n\n") != std::string_view::npos)
        return Head::kReady;
      if (static_cast<std::size_t>(n) >= kMaxHead) return Head::kTooLarge;
    }
    const auto now = Clock::now();
    if (now >= until) return Head::kTimeout;
    if (n > 0) {  // part of a head: poll() would return at once, so wait a little
      std::this_thread::sleep_for(std::min<Clock::duration>(until - now, std::chrono::milliseconds(10)));
    } else {
      pollfd p{fd, POLLIN, 0};
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count();
      ::poll(&p, 1, static_cast<int>(std::min<long long>(ms + 1, 60000)));
    }
  }
}

// Ends httplib's reading of a connection, on the connection's own worker
// thread: shutdown() alone does not (Linux still returns the data already
// queued, and httplib read a 64 MiB line after a 431, one byte at a time).
// httplib's descriptor number is pointed at a socket pair end whose peer is
// closed: reads see the end at once, the number is never free for reuse, and
// the socket itself is closed with watch_fd when the job ends.
void cut_off(Conn& c) {
  ::shutdown(c.watch_fd, SHUT_RDWR);
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) return;
  ::close(sv[1]);
  ::dup3(sv[0], c.fd, O_CLOEXEC);
  ::close(sv[0]);
}

// Waits for the head of the connection's next request (see above); false
// when the connection was closed instead (too large a head, or idle until
// `until`).
bool gate_next_request(Conn& c, Clock::time_point until, bool close_when_idle) {
  switch (wait_for_head(c.watch_fd, until)) {
    case Head::kReady:
      return true;
    case Head::kGone:
      return false;
    case Head::kTimeout:
      if (close_when_idle) cut_off(c);
      return !close_when_idle;
    case Head::kTooLarge:
      break;
  }
  const std::string body = R"({"code":"HeaderTooLarge","message":"request line and headers over )" +
                           std::to_string(kMaxHead) + R"( bytes"})";
  const std::string msg =
      "HTTP/1.1 431 Request Header Fields Too Large\r\nContent-Type: application/json\r\n"
      "Connection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  (void)!::send(c.watch_fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  cut_off(c);
  return false;
}

// httplib's thread pool, each connection's job run under the guard.
class GuardedQueue : public httplib::TaskQueue {
 public:
  GuardedQueue(std::size_t threads, ConnectionGuard& guard) : pool_(threads), guard_(guard) {}
  void enqueue(std::function<void()> fn) override {
    std::shared_ptr<Conn> c = guard_.adopt();
    pool_.enqueue([this, c, fn = std::move(fn)] {
      t_conn = c.get();
      // The first request's head, within the header deadline (the watcher
      // closes a connection past it).
      if (c && !c->refused)
        gate_next_request(*c, Clock::time_point(Clock::duration(c->deadline.load())), false);
      fn();  // serves the connection and closes its socket
      t_conn = nullptr;
      if (c) guard_.release(c);
    });
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  httplib::ThreadPool pool_;
  ConnectionGuard& guard_;
};

// A response after which the connection is closed. httplib keeps a connection
// open after any response it wrote completely and reads what follows as the
// next request, so a refused request's unread body would be parsed (and
// buffered, line by line) as headers. A content provider that reports failure
// once it has written the whole body makes httplib close the connection.
//
// The client may still be sending the body it announced, and a close with
// unread data resets the connection: a client that reads its answer only
// after sending (httplib's does) would lose it. So the connection is half-
// closed and what arrives is read and discarded for up to 2 s first (as
// nginx's lingering close): memory stays flat, the thread is held 2 s at most.
void linger(int fd) {
  ::shutdown(fd, SHUT_WR);
  const auto end = Clock::now() + std::chrono::seconds(2);
  char buf[65536];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) break;
  }
}

void send_and_close(httplib::Response& res, ApiResponse&& a) {
  res.status = a.status;
  for (const auto& [k, v] : a.headers) res.set_header(k, v);
  auto body = std::make_shared<std::string>(std::move(a.body));
  res.set_content_provider(body->size(), a.content_type,
                           [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             if (t_conn) t_conn->closing = true;
                             if (sink.write(body->data() + offset, length) && t_conn)
                               linger(t_conn->watch_fd);
                             return false;
                           });
}

bool iequals_prefix(const std::string& s, const char* prefix) {
  for (std::size_t i = 0; prefix[i]; ++i)
    if (i >= s.size() ||
        std::tolower(static_cast<unsigned char>(s[i])) != static_cast<unsigned char>(prefix[i]))
      return false;
  return true;
}
}  // namespace

// Static files in memory: the web root is small (the dashboard, a charting
// library) and was read from disk on every request. An entry is keyed by the
// request path and holds the resolved file (inside the web root, checked when
// the entry was made) and its stamp; every request stat()s the requested path
// again (one syscall, following symlinks as the resolution does) and reads and
// re-checks the file whenever the stamp differs, so a changed, replaced or
// removed file is served as it is now. Files modified within the last 2 s are
// not kept (a write within the same timestamp tick as our read would leave the
// stamp unchanged), nor files over 8 MiB; at most 64 MiB in all.
class StaticFileCache {
 public:
  struct Entry {
    fs::path full;
    FileStamp stamp;
    std::shared_ptr<const std::string> body;
    std::string mime;
  };
  static constexpr std::size_t kMaxFile = 8u << 20, kMaxTotal = 64u << 20;

  std::shared_ptr<const Entry> find(const std::string& rel, const fs::path& requested) {
    std::shared_ptr<const Entry> e;
    {
      std::shared_lock<std::shared_mutex> lock(mu_);
      auto it = entries_.find(rel);
      if (it == entries_.end()) return nullptr;
      e = it->second;
    }
    struct stat st {};
    if (::stat(requested.c_str(), &st) != 0 || !(stamp_of(st) == e->stamp)) {
      erase(rel);
      return nullptr;
    }
    return e;
  }
  void put(const std::string& rel, std::shared_ptr<const Entry> e) {
    const auto age = std::chrono::system_clock::now().time_since_epoch() -
                     std::chrono::nanoseconds(e->stamp.mtime_ns);
    if (e->body->size() > kMaxFile || age < std::chrono::seconds(2)) return;
    std::unique_lock<std::shared_mutex> lock(mu_);
    auto it = entries_.find(rel);
    if (it != entries_.end()) {
      total_ -= it->second->body->size();
      entries_.erase(it);
    }
    if (total_ + e->body->size() > kMaxTotal) return;
    total_ += e->body->size();
    entries_.emplace(rel, std::move(e));
  }
  void erase(const std::string& rel) {
    std::unique_lock<std::shared_mutex> lock(mu_);
    auto it = entries_.find(rel);
    if (it == entries_.end()) return;
    total_ -= it->second->body->size();
    entries_.erase(it);
  }

 private:
  std::shared_mutex mu_;
  std::unordered_map<std::string, std::shared_ptr<const Entry>> entries_;
  std::size_t total_ = 0;
};

struct Server::Impl {
  using Entry = StaticFileCache::Entry;
  ServerOptions options;
  ServerConfig config;
  Router router;
  std::unique_ptr<ConnectionGuard> guard;  // outlives svr (its jobs use it)
  httplib::Server svr;
  fs::path root;
  StaticFileCache static_cache;
  std::mutex run_mu;
  bool stopped = false, run_called = false;
  std::atomic<bool> run_done{false};

  void log(const httplib::Request& req, int status, double ms, const std::string& who) {
    if (!options.access_log) return;
    // The path only: tokens travel in the Authorization header, never logged.
    // One write(2) of the whole line, no lock of ours: std::cerr under a mutex
    // made one write per << (unbuffered), and a preempted holder stalled
    // every other worker. Lines up to PIPE_BUF are not interleaved on a pipe.
    char num[64];
    std::snprintf(num, sizeof num, " %d %.3gms ", status, ms);
    std::string line = req.method + " " + req.path + num + who + "\n";
    for (std::size_t off = 0; off < line.size();) {
      const ssize_t n = ::write(STDERR_FILENO, line.data() + off, line.size() - off);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
  }

  double ms_since(Clock::time_point t0) const {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }

  void api(const httplib::Request& req, httplib::Response& res, std::string body) {
    auto t0 = std::chrono::steady_clock::now();
    ApiRequest a;
    a.method = req.method;
    a.path = req.path;
    for (const auto& [k, v] : req.params) a.query[k] = v;
    a.body = std::move(body);
    a.content_type = req.get_header_value("Content-Type");
    auto who = config.authenticate(req.get_header_value("Authorization"));
    ApiResponse out;
    if (!who) {
      out = error_response(401, "Unauthorized", "invalid bearer token");
      out.headers["WWW-Authenticate"] = "Bearer";
    } else {
      a.who = *who;
      try {
        out = router.dispatch(a);
      } catch (const std::exception& e) {
        std::cerr << "internal error on " << req.method << " " << req.path << ": " << e.what()
                  << "\n";
        out = error_response(500, "Internal", "internal error");
      }
    }
    out.headers.emplace("Cache-Control", "no-store");
    const int status = out.status;
    guard->responding();
    send(res, std::move(out));
    log(req, status,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
        a.who.name.empty() ? "-" : a.who.name);
  }

  // Refuses a request before its body is read, and closes the connection.
  void refuse(const httplib::Request& req, httplib::Response& res, ApiResponse&& a,
              const std::string& who = "-") {
    const int status = a.status;
    a.headers.emplace("Cache-Control", "no-store");
    guard->responding();
    send_and_close(res, std::move(a));
    log(req, status, 0, who);
  }

  // Runs once a request's headers are read, before any body: everything that
  // can be decided from the headers is decided here, so a refused upload
  // costs no memory and little time, whatever its length or encoding.
  httplib::Server::HandlerResponse preroute(const httplib::Request& req, httplib::Response& res) {
    using HR = httplib::Server::HandlerResponse;
    const bool chunked = req.has_header("Transfer-Encoding");
    const bool has_length = req.has_header("Content-Length");
    const std::string cl = req.get_header_value("Content-Length");
    std::uint64_t length = 0;
    if (has_length) {
      const bool digits = !cl.empty() && cl.size() <= 19 &&
                          std::all_of(cl.begin(), cl.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
      if (!digits || req.get_header_value_count("Content-Length") > 1) {
        refuse(req, res, error_response(400, "BadRequest", "Content-Length: not a byte count"));
        return HR::Handled;
      }
      length = std::stoull(cl);
    }
    const bool body_method = req.method == "POST" || req.method == "PUT" ||
                             req.method == "PATCH" || req.method == "DELETE";
    if (req.method == "PRI") {  // HTTP/2 preface: httplib would read to the end of the stream
      refuse(req, res, error_response(400, "BadRequest", "HTTP/2 is not served"));
      return HR::Handled;
    }
    if (!chunked && length == 0) {  // no body (RFC 9112 6.3: neither header means none)
      guard->serving();
      return HR::Unhandled;
    }
    // A body follows the headers.
    if (!body_method) {
      refuse(req, res, error_response(400, "BadRequest", req.method + " takes no request body"));
      return HR::Handled;
    }
    if (req.path.rfind("/api/", 0) != 0) {
      ApiResponse a = error_response(405, "MethodNotAllowed", "static files are read with GET");
      a.headers["Allow"] = "GET, HEAD";
      refuse(req, res, std::move(a));
      return HR::Handled;
    }
    auto who = config.authenticate(req.get_header_value("Authorization"));
    if (!who) {
      ApiResponse a = error_response(401, "Unauthorized", "invalid bearer token");
      a.headers["WWW-Authenticate"] = "Bearer";
      refuse(req, res, std::move(a));
      return HR::Handled;
    }
    const std::string name = who->name.empty() ? "-" : who->name;
    if (auto refused = router.refusal(req.method, req.path, *who)) {
      refuse(req, res, std::move(*refused), name);
      return HR::Handled;
    }
    if (iequals_prefix(req.get_header_value("Content-Type"), "multipart/")) {
      refuse(req, res,
             error_response(415, "UnsupportedMediaType",
                            "send the file itself as the request body "
                            "(Content-Type: application/octet-stream), not as a multipart form"),
             name);
      return HR::Handled;
    }
    if (length > config.max_body_bytes) {
      refuse(req, res, too_large(), name);
      return HR::Handled;
    }
    guard->reading_body();
    return HR::Unhandled;
  }

  ApiResponse too_large() const {
    return error_response(413, "PayloadTooLarge",
                          "request body over the limit of " +
                              std::to_string(config.max_body_bytes) + " bytes (max_body_bytes)");
  }

  // An API request with a body (any encoding): read under max_body_bytes,
  // counted as it arrives, then dispatched.
  void api_with_body(const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader& read) {
    // Without Content-Length and Transfer-Encoding a request has no body;
    // httplib would read one until the client closes (curl -X POST hung).
    if (!req.has_header("Content-Length") && !req.has_header("Transfer-Encoding"))
      return api(req, res, {});
    std::string body;
    bool over = false;
    const std::size_t limit = config.max_body_bytes;
    const bool ok = read([&](const char* data, std::size_t n) {
      if (n > limit - body.size()) {
        over = true;
        return false;
      }
      body.append(data, n);
      return true;
    });
    if (over) return refuse(req, res, too_large());
    if (!ok) return refuse(req, res, error_response(400, "BadRequest", "the request body could not be read"));
    guard->serving();
    api(req, res, std::move(body));
  }

  void static_file(const httplib::Request& req, httplib::Response& res) {
    std::string rel = req.path;
    if (rel.empty() || rel.back() == '/') rel += "index.html";
    fs::path p = fs::path(rel).relative_path();
    for (const auto& part : p)
      if (part == ".." || part == ".") return send(res, error_response(404, "NotFound", "no such file"));
    const fs::path requested = root / p;
    auto entry = static_cache.find(rel, requested);
    if (!entry) {
      std::error_code ec;
      fs::path full = fs::weakly_canonical(requested, ec);
      const std::string rs = root.string(), fsx = full.string();
      // Inside the web root: the root itself followed by a separator.
      const bool inside = !ec && fsx.size() > rs.size() && fsx.compare(0, rs.size(), rs) == 0 &&
                          (rs.back() == '/' || fsx[rs.size()] == '/');
      if (!inside || !fs::is_regular_file(full, ec))
        return send(res, error_response(404, "NotFound", "no such file"));
      auto e = std::make_shared<Entry>();
      auto body = std::make_shared<std::string>();
      if (!read_file(full, *body, e->stamp))
        return send(res, error_response(404, "NotFound", "no such file"));
      e->full = full;
      e->body = std::move(body);
      e->mime = mime_type(full);
      entry = e;
      static_cache.put(rel, std::move(e));
    }
    res.status = 200;
    res.set_content(*entry->body, entry->mime);
  }
};

Server::Server(ServerOptions options, ServerConfig config, Router router)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->config = std::move(config);
  impl_->router = std::move(router);
  std::error_code ec;
  impl_->root = fs::weakly_canonical(fs::absolute(impl_->options.web_root), ec);
  Impl* im = impl_.get();
  const int threads = std::max(2, impl_->options.threads);
  im->guard = std::make_unique<ConnectionGuard>(im->config);
  ConnectionGuard* guard = im->guard.get();
  im->svr.new_task_queue = [threads, guard] {
    return new GuardedQueue(static_cast<std::size_t>(threads), *guard);
  };
  im->svr.set_payload_max_length(im->config.max_body_bytes);
  im->svr.set_keep_alive_max_count(1000);
  im->svr.set_keep_alive_timeout(kKeepAliveS);
  // Headers and body go out in separate writes: without TCP_NODELAY the body
  // waits for the client's delayed ACK (40 ms) whenever Nagle holds it back.
  im->svr.set_tcp_nodelay(true);
  im->svr.set_pre_routing_handler(
      [im](const httplib::Request& q, httplib::Response& r) { return im->preroute(q, r); });
  // Called once a response is written: the next request's time starts.
  // Called once a response is written: the next request's time starts, and
  // on a connection kept alive its head is awaited through the gate, for as
  // long as httplib keeps an idle connection (5 s, its default).
  im->svr.set_logger([guard](const httplib::Request& req, const httplib::Response& res) {
    guard->ready_for_request();
    const bool kept = res.get_header_value("Connection") != "close" &&
                      (req.version != "HTTP/1.0" || req.get_header_value("Connection") == "Keep-Alive");
    if (t_conn && !t_conn->closing && kept)
      gate_next_request(*t_conn, Clock::now() + std::chrono::seconds(kKeepAliveS), true);
  });
  const auto with_body = [im](const httplib::Request& q, httplib::Response& r,
                              const httplib::ContentReader& read) { im->api_with_body(q, r, read); };
  const auto static_only = [im](const httplib::Request& q, httplib::Response& r,
                                const httplib::ContentReader&) {
    ApiResponse a = error_response(405, "MethodNotAllowed", "static files are read with GET");
    a.headers["Allow"] = "GET, HEAD";
    im->guard->responding();
    send(r, std::move(a));
    im->log(q, 405, 0, "-");
  };
  im->svr.Get(R"(/api/.*)", [im](const httplib::Request& q, httplib::Response& r) { im->api(q, r, {}); });
  for (const char* pattern : {R"(/api/.*)", R"(/.*)"}) {
    const bool api = pattern[1] == 'a';
    const httplib::Server::HandlerWithContentReader h = api ? httplib::Server::HandlerWithContentReader(with_body)
                                                            : httplib::Server::HandlerWithContentReader(static_only);
    im->svr.Post(pattern, h);
    im->svr.Put(pattern, h);
    im->svr.Patch(pattern, h);
    im->svr.Delete(pattern, h);
  }
  im->svr.Get(R"(/.*)", [im](const httplib::Request& q, httplib::Response& r) {
    auto t0 = std::chrono::steady_clock::now();
    im->static_file(q, r);
    im->guard->responding();
    im->log(q, r.status, im->ms_since(t0), "-");
  });
  // Errors produced by httplib itself (413 over the body limit, 400 malformed
  // request, 404 for unrouted methods) get the same JSON error shape.
  im->svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty() || res.content_provider_) return;
    std::string code = res.status == 413 ? "PayloadTooLarge"
                       : res.status == 404 ? "NotFound"
                       : res.status == 400 ? "BadRequest"
                                           : "Error";
    std::string msg = res.status == 413   ? "request body over the configured limit"
                      : res.status == 404 ? "no such resource"
                      : res.status == 400 ? "malformed request"
                                          : "request failed";
    res.set_content(nlohmann::json{{"code", code}, {"message", msg}}.dump(), "application/json");
  });
  im->svr.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                                   std::exception_ptr) {
    res.status = 500;
    res.set_content(R"({"code":"Internal","message":"internal error"})", "application/json");
  });
}

Server::~Server() { stop(); }

int Server::bind() {
  int port = impl_->options.port == 0
                 ? impl_->svr.bind_to_any_port(impl_->options.bind)
                 : (impl_->svr.bind_to_port(impl_->options.bind, impl_->options.port)
                        ? impl_->options.port
                        : -1);
  if (port <= 0)
    throw std::runtime_error("cannot bind " + impl_->options.bind + ":" +
                             std::to_string(impl_->options.port));
  enlarge_listen_backlog(port);
  impl_->guard->start(port);
  return port;
}

// httplib's stop() does nothing until listen_after_bind() is running: a stop()
// between run() being called and the accept loop starting was lost and run()
// served on for ever (a test stopping a server it had just started hung).
void Server::run() {
  {
    std::lock_guard<std::mutex> lock(impl_->run_mu);
    if (impl_->stopped) return;
    impl_->run_called = true;
  }
  impl_->svr.listen_after_bind();
  impl_->run_done = true;
}
void Server::stop() {
  if (!impl_) return;
  bool called = false;
  {
    std::lock_guard<std::mutex> lock(impl_->run_mu);
    impl_->stopped = true;
    called = impl_->run_called;
  }
  if (!called) return;  // run() will not serve
  while (!impl_->svr.is_running() && !impl_->run_done)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (impl_->svr.is_running()) impl_->svr.stop();
}

}  // namespace ltd::http
