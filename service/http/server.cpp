// The only translation unit that includes httplib.h.
#include "service/http/server.h"

#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>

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

void send(httplib::Response& res, const ApiResponse& a) {
  res.status = a.status;
  for (const auto& [k, v] : a.headers) res.set_header(k, v);
  res.set_content(a.body, a.content_type);
}
}  // namespace

struct Server::Impl {
  ServerOptions options;
  ServerConfig config;
  Router router;
  httplib::Server svr;
  fs::path root;
  std::mutex log_mu;

  void log(const httplib::Request& req, int status, double ms, const std::string& who) {
    if (!options.access_log) return;
    std::lock_guard<std::mutex> lock(log_mu);
    // The path only: tokens travel in the Authorization header, never logged.
    std::cerr << req.method << " " << req.path << " " << status << " " << ms << "ms " << who
              << "\n";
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
    send(res, out);
    log(req, out.status,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
        a.who.name.empty() ? "-" : a.who.name);
  }

  void static_file(const httplib::Request& req, httplib::Response& res) {
    std::string rel = req.path;
    if (rel.empty() || rel.back() == '/') rel += "index.html";
    fs::path p = fs::path(rel).relative_path();
    for (const auto& part : p)
      if (part == ".." || part == ".") return send(res, error_response(404, "NotFound", "no such file"));
    std::error_code ec;
    fs::path full = fs::weakly_canonical(root / p, ec);
    const std::string rs = root.string(), fsx = full.string();
    if (ec || fsx.compare(0, rs.size(), rs) != 0 || !fs::is_regular_file(full, ec))
      return send(res, error_response(404, "NotFound", "no such file"));
    std::ifstream in(full, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    res.status = 200;
    res.set_content(ss.str(), mime_type(full));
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

void Server::run() { impl_->svr.listen_after_bind(); }
void Server::stop() {
  if (impl_ && impl_->svr.is_running()) impl_->svr.stop();
}

}  // namespace ltd::http
