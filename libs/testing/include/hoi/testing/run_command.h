#pragma once
// Runs a shell command for a CLI test and captures what it printed (stdout and stderr together)
// and its exit status.
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace hoi::testing {

struct RunResult {
  int status = -1;     // the exit status; -1 when the command could not start or was killed
  std::string output;  // stdout and stderr, interleaved as printed
};

inline RunResult RunCommand(const std::string& cmd) {
  RunResult r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) r.output += buf;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace hoi::testing
