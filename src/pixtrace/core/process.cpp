#include "pixtrace/core/process.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"

extern char** environ;

namespace fs = std::filesystem;

namespace pixtrace {

bool programAvailable(const std::string& program) {
  if (program.find('/') != std::string::npos) return access(program.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    size_t end = dirs.find(':', start);
    if (end == std::string::npos) end = dirs.size();
    std::string dir = dirs.substr(start, end - start);
    if (!dir.empty() && access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

ProgramResult runProgram(const std::vector<std::string>& argv) {
  if (argv.empty()) throw Error("runProgram: no program given");
  if (!programAvailable(argv[0])) throw Error(argv[0], "not found on PATH (scripts/install-deps.sh installs it)");
  // The output goes to a temporary file rather than a pipe, so a chatty program never blocks on a full pipe.
  char logName[] = "/tmp/pixtrace-program-XXXXXX";
  int log = mkstemp(logName);
  if (log < 0) throw Error(argv[0], std::string("cannot create a temporary log file (") + std::strerror(errno) + ")");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, log, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log, STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  int spawned = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(log);
  ProgramResult result;
  if (spawned == 0) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.output = readTextFile(logName);
  }
  std::remove(logName);
  if (spawned != 0) throw Error(argv[0], std::string("cannot start (") + std::strerror(spawned) + ")");
  return result;
}

std::string lastLine(const std::string& output) {
  size_t end = output.find_last_not_of(" \r\n\t");
  if (end == std::string::npos) return "";
  size_t start = output.find_last_of("\r\n", end);
  return output.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1);
}

}  // namespace pixtrace
