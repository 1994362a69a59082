// `serve`'s config read strictly and the stores it refuses: unknown keys and
// duplicate tokens named, a web root outside the static folder only with
// explicit consent, a store of a newer schema refused at start.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "service/http/config.h"
#include "service/store/sqlite.h"
#include "service/store/store.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Runs a command line, returns its exit code and what it printed.
int run(const std::string& cmd, std::string& out) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  return WEXITSTATUS(::pclose(p));
}

// Finding 9: unknown config keys were ignored (a typo'd limit silently kept
// the default), one token for two principals meant the last won.
TEST(ServerConfigStrictTest, UnknownKeysAndDuplicateTokensAreRefusedNamingTheKey) {
  using ltd::http::ServerConfig;
  auto message = [](const json& j) {
    try {
      ServerConfig::from_json(j);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message({{"max_body_byte", 10}}).find("config.max_body_byte: unknown key"), std::string::npos)
      << message({{"max_body_byte", 10}});
  EXPECT_NE(message({{"tokens", {{{"role", "admin"}, {"token", "long-enough-token-123"}, {"rol", "x"}}}}})
                .find("config.tokens[0].rol: unknown key"),
            std::string::npos);
  const json dup = {{"tokens",
                     {{{"name", "d"}, {"role", "driver"}, {"driver_id", "1"}, {"token", "same-token-0123456789"}},
                      {{"name", "a"}, {"role", "admin"}, {"token", "same-token-0123456789"}}}}};
  EXPECT_NE(message(dup).find("config.tokens[1].token: the same token as config.tokens[0]"),
            std::string::npos)
      << message(dup);
  EXPECT_NE(message({{"max_body_bytes", "64"}}).find("config.max_body_bytes"), std::string::npos);
  EXPECT_NE(message({{"web_root", 5}}).find("config.web_root: must be a string"), std::string::npos);
  EXPECT_EQ(message({{"max_body_bytes", 10}, {"header_timeout_s", 5}}), "(accepted)");
}

// Finding 9: `web_root: "/"` served /etc/passwd. A web root outside the
// static folder is refused unless allow_web_root_outside_static says so.
TEST(ServerConfigStrictTest, WebRootOutsideTheStaticFolderNeedsExplicitConsent) {
  using ltd::http::ServerConfig;
  const fs::path base = fs::temp_directory_path() / ("ltd_webroot_" + std::to_string(::getpid()));
  fs::create_directories(base / "static" / "sub");
  fs::create_directories(base / "staticx");
  const std::string st = (base / "static").string();
  EXPECT_EQ(ServerConfig::from_json(json::object()).resolve_web_root(st), st);
  EXPECT_EQ(ServerConfig::from_json({{"web_root", st + "/sub"}}).resolve_web_root(st), st + "/sub");
  for (const std::string& bad : {std::string("/"), (base / "staticx").string(), st + "/../staticx", std::string("/etc")}) {
    try {
      ServerConfig::from_json({{"web_root", bad}}).resolve_web_root(st);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("allow_web_root_outside_static"), std::string::npos);
    }
  }
  EXPECT_EQ(ServerConfig::from_json({{"web_root", "/etc"}, {"allow_web_root_outside_static", true}})
                .resolve_web_root(st),
            "/etc");
  fs::remove_all(base);
}

// `serve --config` with a web root outside web_static/ refuses to start.
TEST(ServeCommandTest, RefusesAConfigWithAnUnknownKeyOrAWebRootOutside) {
  const fs::path dir = fs::temp_directory_path() / ("ltd_serve_cfg_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  { ltd::store::Store s((dir / "t.db").string()); }
  for (const std::string& cfg : {std::string(R"({"web_root": "/"})"), std::string(R"({"max_body_byte": 1})")}) {
    std::ofstream(dir / "c.json") << cfg;
    std::string out;
    const int rc = run(std::string("cd ") + LTD_SOURCE_DIR + " && timeout 10 " + LTDSCORE_BIN +
                           " serve --quiet --port 0 --db " + (dir / "t.db").string() + " --config " +
                           (dir / "c.json").string(),
                       out);
    EXPECT_NE(rc, 0) << cfg;
    EXPECT_NE(rc, 124) << cfg << ": served (killed by timeout)";
    EXPECT_NE(out.find("config."), std::string::npos) << out;
  }
  fs::remove_all(dir);
}

// `--web-root /` was taken as given (the operator's choice) and served
// /etc/passwd like the config's web_root did: it is checked the same way now,
// and --allow-web-root-outside-static is the explicit consent.
TEST(ServeCommandTest, WebRootFlagOutsideTheStaticFolderIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("ltd_serve_flag_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string db = (dir / "t.db").string();
  { ltd::store::Store s(db); }
  for (const std::string& root : {std::string("/"), std::string("/etc"), dir.string()}) {
    std::string out;
    const int rc = run(std::string("cd ") + LTD_SOURCE_DIR + " && timeout 10 " + LTDSCORE_BIN +
                           " serve --quiet --port 0 --db " + db + " --web-root " + root,
                       out);
    EXPECT_EQ(rc, 2) << root << ": " << out;
    EXPECT_NE(out.find("--web-root: "), std::string::npos) << out;
    EXPECT_NE(out.find("outside the static folder"), std::string::npos) << out;
    EXPECT_NE(out.find("--allow-web-root-outside-static"), std::string::npos) << out;
  }
  // Inside the static folder it starts (killed by the timeout while serving: 124).
  std::string out;
  EXPECT_EQ(run(std::string("cd ") + LTD_SOURCE_DIR + " && timeout 2 " + LTDSCORE_BIN +
                    " serve --quiet --port 0 --db " + db + " --web-root web_static",
                out),
            124)
      << out;
  out.clear();
  EXPECT_EQ(run(std::string("cd ") + LTD_SOURCE_DIR + " && timeout 2 " + LTDSCORE_BIN +
                    " serve --quiet --port 0 --db " + db + " --web-root " + dir.string() +
                    " --allow-web-root-outside-static",
                out),
            124)
      << out;
  fs::remove_all(dir);
}

// A config that is not JSON: the message names the file and where it breaks
// (it said only "not valid JSON").
TEST(ServeCommandTest, ConfigParseErrorNamesFileLineAndColumn) {
  const fs::path dir = fs::temp_directory_path() / ("ltd_serve_json_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string db = (dir / "t.db").string();
  { ltd::store::Store s(db); }
  std::ofstream(dir / "c.json") << "{\n  \"max_points\": 10,\n  \"tokens\": [}\n";
  std::string out;
  const int rc = run(std::string("timeout 10 ") + LTDSCORE_BIN + " serve --quiet --port 0 --db " +
                         db + " --config " + (dir / "c.json").string(),
                     out);
  EXPECT_EQ(rc, 3) << out;
  EXPECT_NE(out.find((dir / "c.json").string() + ": not valid JSON: "), std::string::npos) << out;
  EXPECT_NE(out.find("line 3, column 14"), std::string::npos) << out;
  fs::remove_all(dir);
}

// Finding 8: serve served a store with a newer schema (health "ok", uploads
// 500). It refuses it now, naming the versions, as `trips` does.
TEST(ServeCommandTest, RefusesAStoreWithANewerSchema) {
  const fs::path dir = fs::temp_directory_path() / ("ltd_serve_newer_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string db = (dir / "t.db").string();
  { ltd::store::Store s(db); }
  {
    ltd::store::Connection c(db);
    c.exec("PRAGMA user_version=99");
  }
  std::string out;
  const int rc = run(std::string("timeout 10 ") + LTDSCORE_BIN + " serve --quiet --port 0 --db " + db, out);
  EXPECT_NE(rc, 0);
  EXPECT_NE(rc, 124) << "served the newer store until killed";
  EXPECT_NE(out.find("99"), std::string::npos) << out;
  EXPECT_NE(out.find("newer"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
