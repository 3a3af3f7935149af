// Test helpers for running the real binaries (atomd, atom-health, atom-bridge) as children:
// posix_spawn with piped stdin/stdout, stderr into a file; reading stdout line by line with a
// timeout; waiting for the exit with a timeout; a scratch directory removed afterwards.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

extern char** environ;

namespace atom::testing {

struct Child {
  pid_t pid = -1;      // -1: could not be started
  int stdin_fd = -1;   // write end of the child's stdin (SpawnOptions::pipe_stdin)
  int stdout_fd = -1;  // read end of the child's stdout (unless SpawnOptions::stdout_path)
};

struct SpawnOptions {
  bool pipe_stdin = false;                 // else the child inherits ours
  std::filesystem::path stdout_path = {};  // non-empty: stdout into this file instead of a pipe
};

// Starts args[0] (a path) with args; stderr goes into `stderr_path`.
inline Child Spawn(const std::vector<std::string>& args, const std::filesystem::path& stderr_path,
                   const SpawnOptions& options = {}) {
  int in[2] = {-1, -1}, out[2] = {-1, -1};
  if ((options.pipe_stdin && pipe(in) != 0) || pipe(out) != 0) return {};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (options.pipe_stdin) posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
  if (options.stdout_path.empty()) {
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, options.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  }
  for (int fd : {in[0], in[1], out[0], out[1]}) {
    if (fd >= 0) posix_spawn_file_actions_addclose(&actions, fd);
  }
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  Child child;
  if (posix_spawn(&child.pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) child.pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  if (options.pipe_stdin) {
    close(in[0]);
    child.stdin_fd = in[1];
  }
  close(out[1]);
  child.stdout_fd = out[0];
  return child;
}

// Lines of a child's stdout, each waited for at most a timeout.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  // The next line, or nullopt at EOF or after `timeout`.
  std::optional<std::string> Next(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (const std::size_t nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (eof_ || std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      char chunk[4096];
      const ssize_t n = read(fd_, chunk, sizeof chunk);
      if (n <= 0) {
        eof_ = true;
      } else {
        buffer_.append(chunk, static_cast<std::size_t>(n));
      }
    }
  }
  bool eof() const { return eof_; }

 private:
  int fd_;
  std::string buffer_;
  bool eof_ = false;
};

// Exit code of the child (128 + signal if killed), or -1 if it did not exit within `timeout`
// (then it is killed).
inline int WaitExit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

// A fresh directory /tmp/<prefix>-XXXXXX, removed with its contents at destruction.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& prefix) {
    std::string pattern = "/tmp/" + prefix + "-XXXXXX";
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    if (!path_.empty()) std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  // The whole file `name` in this directory ("" if missing).
  std::string Read(const std::string& name) const {
    std::ifstream in(path_ / name);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::filesystem::path path_;
};

}  // namespace atom::testing
