// The only translation unit that includes httplib.h.
#include "service/http/server.h"

#include <httplib.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <shared_mutex>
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

  void api(const httplib::Request& req, httplib::Response& res) {
    auto t0 = std::chrono::steady_clock::now();
    ApiRequest a;
    a.method = req.method;
    a.path = req.path;
    for (const auto& [k, v] : req.params) a.query[k] = v;
    a.body = req.body;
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
    send(res, std::move(out));
    log(req, status,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
        a.who.name.empty() ? "-" : a.who.name);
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
  im->svr.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  im->svr.set_payload_max_length(im->config.max_body_bytes);
  im->svr.set_keep_alive_max_count(1000);
  // Headers and body go out in separate writes: without TCP_NODELAY the body
  // waits for the client's delayed ACK (40 ms) whenever Nagle holds it back.
  im->svr.set_tcp_nodelay(true);
  im->svr.Get(R"(/api/.*)", [im](const httplib::Request& q, httplib::Response& r) { im->api(q, r); });
  im->svr.Post(R"(/api/.*)", [im](const httplib::Request& q, httplib::Response& r) { im->api(q, r); });
  im->svr.Get(R"(/.*)", [im](const httplib::Request& q, httplib::Response& r) {
    auto t0 = std::chrono::steady_clock::now();
    im->static_file(q, r);
    im->log(q, r.status,
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
            "-");
  });
  // Errors produced by httplib itself (413 over the body limit, 400 malformed
  // request, 404 for unrouted methods) get the same JSON error shape.
  im->svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return;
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
