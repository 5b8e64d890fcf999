#pragma once
// Starting the real `bagnold` executable from a test and waiting for it, as a user (or a batch
// system that kills jobs) would. BAGNOLD_EXECUTABLE comes from the test's compile definitions.
#include <fcntl.h>
#include <filesystem>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <catch2/catch.hpp>

extern char** environ;

namespace bagnold::test {

// Starts `bagnold args...` with stdout and stderr in `log`; returns the pid.
inline pid_t spawn_bagnold(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> all{BAGNOLD_EXECUTABLE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(all.size() + 1);
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(rc == 0);
  return pid;
}

// The exit status, or minus the signal that ended the process.
inline int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

} // namespace bagnold::test
