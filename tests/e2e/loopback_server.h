#pragma once
// `ltdscore serve` in-process on a free loopback port, for the e2e tests: the
// API router of an ApiContext over one store file, the dashboard's static
// files from the source tree, no access log.
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <thread>

#include "service/http/context.h"
#include "service/http/server.h"

namespace ltd::e2e {

class LoopbackServer {
 public:
  LoopbackServer(const std::string& db_path, const nlohmann::json& config) {
    ctx_.db_path = db_path;
    ctx_.version = "test";
    ctx_.config = http::ServerConfig::from_json(config);
    http::ServerOptions so;
    so.port = 0;
    so.web_root = std::string(LTD_SOURCE_DIR) + "/web_static";
    so.access_log = false;
    server_ = std::make_unique<http::Server>(so, ctx_.config, http::build_router(ctx_));
    port_ = server_->bind();
    thread_ = std::thread([this] { server_->run(); });
  }
  ~LoopbackServer() {
    server_->stop();
    thread_.join();
  }
  LoopbackServer(const LoopbackServer&) = delete;
  LoopbackServer& operator=(const LoopbackServer&) = delete;
  int port() const { return port_; }

 private:
  http::ApiContext ctx_;
  std::unique_ptr<http::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace ltd::e2e
