// `ltdscore serve --db DB [--bind 127.0.0.1] [--port 8080] [--config FILE] [--checks FILE]`
#include <nlohmann/json.hpp>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "service/cli/command.h"
#include "service/http/context.h"
#include "service/http/server.h"
#include "service/store/checks_config.h"
#include "service/store/sqlite.h"
#include "service/store/store.h"

#ifndef LTD_VERSION
#define LTD_VERSION "dev"
#endif
#ifndef LTD_WEB_STATIC_DIR
#define LTD_WEB_STATIC_DIR "web_static"
#endif

namespace {
struct Opts {
  std::string db, bind = "127.0.0.1", config, web_root, checks;
  int port = 8080;
  int threads = 64;
  bool quiet = false;
  bool allow_outside_static = false;
};

ltd::cli::Command reg{
    "serve", "Serve the HTTP API and the dashboard", [](CLI::App& app) {
      auto o = std::make_shared<Opts>();
      app.add_option("--db", o->db, "Store (SQLite file)")->required();
      app.add_option("--bind", o->bind, "Address to listen on")->capture_default_str();
      app.add_option("--port", o->port, "TCP port (0 = any free port)")
          ->check(CLI::Range(0, 65535))
          ->capture_default_str();
      app.add_option("--config", o->config, "Server config JSON (tokens, limits; docs/api.md)")
          ->check(CLI::ExistingFile);
      app.add_option("--checks", o->checks,
                     "Checks config the API's rescore analyses with, as score --checks "
                     "(docs/checks.md); overrides the config's \"checks\"");
      app.add_option("--web-root", o->web_root,
                     "Dashboard folder (default: web_static/); must lie in web_static/ unless "
                     "--allow-web-root-outside-static (everything below it is served to anyone)");
      app.add_flag("--allow-web-root-outside-static", o->allow_outside_static,
                   "Let --web-root name a folder outside web_static/");
      app.add_option("--threads", o->threads,
                     "Worker threads: each serves one keep-alive connection at a time, so "
                     "this many clients are served at once")
          ->check(CLI::Range(2, 512))
          ->capture_default_str();
      app.add_flag("--quiet", o->quiet, "No access log");
      return [o]() -> int {
        namespace fs = std::filesystem;
        if (!fs::exists(o->db)) {
          std::cerr << "ltdscore serve: no store at " << o->db << " (run ingest first)\n";
          return ltd::cli::kExitFailure;
        }
        // A store of a newer schema than this binary knows is refused (as
        // every other command does): served, it answered health "ok" and
        // failed every upload.
        {
          ltd::store::Connection probe(o->db, /*read_only=*/true);
          const int have = ltd::store::user_version(probe);
          if (have > ltd::store::known_schema_version()) {
            std::cerr << "ltdscore serve: " << o->db << ": store schema version " << have
                      << " is newer than this binary knows (" << ltd::store::known_schema_version()
                      << "); upgrade ltdscore\n";
            return ltd::cli::kExitFailure;
          }
        }
        ltd::http::ApiContext ctx;
        ctx.db_path = o->db;
        ctx.version = LTD_VERSION;
        if (!o->config.empty()) {
          std::ifstream in(o->config);
          nlohmann::json j;
          try {
            j = nlohmann::json::parse(in);
          } catch (const nlohmann::json::parse_error& e) {
            // e.g. "parse error at line 3, column 14: syntax error ... unexpected '}'"
            std::cerr << "ltdscore serve: " << o->config << ": not valid JSON: " << e.what()
                      << "\n";
            return ltd::cli::kExitFailure;
          }
          try {
            ctx.config = ltd::http::ServerConfig::from_json(j);
          } catch (const std::invalid_argument& e) {
            std::cerr << "ltdscore serve: " << o->config << ": " << e.what() << "\n";
            return ltd::cli::kExitFailure;
          }
        }
        // The depot's checks config: the rescore then analyses as `score --checks`
        // with the same file does (one parameter hash). Refused like score refuses it.
        if (const std::string checks = !o->checks.empty() ? o->checks : ctx.config.checks;
            !checks.empty()) {
          try {
            ltd::store::load_checks_config(checks, ctx.check_rules, ctx.check_options);
          } catch (const ltd::store::ChecksConfigError& e) {
            std::cerr << "ltdscore serve: error: " << e.what() << "\n";
            return ltd::cli::kExitUsage;
          }
        }
        // The web root (config web_root, or --web-root over it) must lie in the
        // static folder unless explicitly allowed (allow_web_root_outside_static /
        // --allow-web-root-outside-static): `--web-root /` served /etc/passwd.
        const std::string static_dir = fs::exists("web_static") ? "web_static" : LTD_WEB_STATIC_DIR;
        std::string config_root;
        try {
          config_root = ctx.config.resolve_web_root(static_dir);
        } catch (const std::invalid_argument& e) {
          std::cerr << "ltdscore serve: " << o->config << ": " << e.what() << "\n";
          return ltd::cli::kExitFailure;
        }
        if (!o->web_root.empty()) {
          ltd::http::ServerConfig flag = ctx.config;
          flag.web_root = o->web_root;
          flag.allow_web_root_outside_static = o->allow_outside_static;
          try {
            (void)flag.resolve_web_root(static_dir, "--web-root");
          } catch (const std::invalid_argument& e) {
            std::cerr << "ltdscore serve: " << e.what() << "\n";
            return ltd::cli::kExitUsage;
          }
        }
        ltd::http::ServerOptions so;
        so.bind = o->bind;
        so.port = o->port;
        so.threads = o->threads;
        so.access_log = !o->quiet;
        so.web_root = !o->web_root.empty() ? o->web_root : config_root;
        // Block the stop signals in every thread; one thread waits for them.
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
        auto router = ltd::http::build_router(ctx);
        ltd::http::Server server(so, ctx.config, std::move(router));
        const int port = server.bind();
        std::cout << "serving http://" << o->bind << ":" << port << "/" << std::endl;
        std::thread waiter([&] {
          int sig = 0;
          sigwait(&set, &sig);
          server.stop();
        });
        server.run();
        pthread_kill(waiter.native_handle(), SIGTERM);
        waiter.join();
        return ltd::cli::kExitOk;
      };
    }};
}  // namespace
