#pragma once
// The HTTP server (cpp-httplib lives only in server.cpp). Routes under /api/
// go to the Router; everything else is a static file from the web root, with
// no way out of it.
#include <memory>
#include <string>

#include "service/http/api.h"
#include "service/http/config.h"

namespace ltd::http {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  // 0 = any free port (tests)
  std::string web_root;
  int threads = 64;  // one per concurrently served keep-alive connection
  bool access_log = true;  // method, path, status, ms, principal name; never tokens
};

class Server {
 public:
  Server(ServerOptions options, ServerConfig config, Router router);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  int bind();    // binds, returns the port; throws std::runtime_error
  void run();    // serves until stop(); call after bind()
  void stop();   // thread-safe

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ltd::http
