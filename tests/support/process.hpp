#pragma once
// Starting the real `bagnold` executable from a test and waiting for it, as a user (or a batch
// system that kills jobs) would. BAGNOLD_EXECUTABLE comes from the test's compile definitions.
#include <chrono>
#include <csignal>
#include <cstdint>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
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

// A spawned bagnold that is killed and reaped if the test leaves before waiting for it (a failed
// REQUIRE), so that no orphan runs on beside the next tests, writing into a folder being removed.
class Child {
public:
  explicit Child(pid_t pid) : pid_(pid) {}
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  [[nodiscard]] pid_t pid() const { return pid_; }
  // As wait_for; the process is then gone.
  int wait() {
    const int status = wait_for(pid_);
    pid_ = 0;
    return status;
  }

private:
  pid_t pid_;
};

// Waits (up to a minute) until the process catches `signal` (its handler installed, from the
// SigCgt mask of /proc/<pid>/status), so that a signal sent next is handled, not fatal. False if
// it never did, or the process ended.
inline bool wait_until_catching(pid_t pid, int signal) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  const std::string status_file = "/proc/" + std::to_string(pid) + "/status";
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream in(status_file);
    if (!in) return false;
    for (std::string line; std::getline(in, line);) {
      if (line.starts_with("State:") && line.find('Z') != std::string::npos) return false; // ended, not reaped
      if (line.starts_with("SigCgt:")) {
        const std::uint64_t mask = std::stoull(line.substr(7), nullptr, 16);
        if ((mask >> (signal - 1)) & 1U) return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

} // namespace bagnold::test
