#pragma once
// Runs a shell command for a CLI test and captures what it printed (stdout and stderr together)
// and its exit status.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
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

// Runs a shell command with its stdout and stderr written to the file `log` (replaced; its folder
// is made first), for tests that show the log only when a check fails. Returns the exit status;
// -1 when the command could not start or was killed.
inline int RunLogged(const std::string& cmd, const std::filesystem::path& log) {
  std::filesystem::create_directories(log.parent_path());
  const int raw = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return raw != -1 && WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

}  // namespace hoi::testing
