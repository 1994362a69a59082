#pragma once
// Running the ltdscore binary from tests: capture exit code, stdout, stderr.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/store/store_test_util.h"

namespace ltd::testutil {

struct RunResult {
  int exit_code = -1;  // -1: killed by a signal
  std::string out, err;
};

// fork + exec of argv[0] with stdout and stderr to the files `out` and `err`.
inline pid_t spawn(const std::vector<std::string>& argv, const std::string& out,
                   const std::string& err) {
  pid_t pid = fork();
  if (pid == 0) {
    int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

// spawn() with stdout/stderr to temp files; the child's pid is passed to
// `on_start` (if set) before waiting, e.g. to kill it.
template <class OnStart>
RunResult run(const std::vector<std::string>& argv, OnStart on_start) {
  TempDir tmp;
  const std::string out = tmp.file("out"), err = tmp.file("err");
  const pid_t pid = spawn(argv, out, err);
  on_start(pid);
  int status = 0;
  waitpid(pid, &status, 0);
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_all(out);
  r.err = read_all(err);
  return r;
}

inline RunResult run(const std::vector<std::string>& argv) {
  return run(argv, [](pid_t) {});
}

}  // namespace ltd::testutil
