// Structured logs of atomd: one JSON object per line, e.g.
//   {"ts":"2024-05-01T12:00:00.123Z","level":"info","event":"env_created","env_id":"env-…",…}
// Events: server_started / server_stopping / server_stopped, env_created / env_closed /
// env_reclaimed, session_created / session_closed / session_reclaimed, and rpc_error (one
// per failed call: method, code, message, peer). Secrets (the bearer token, TLS keys) are
// never passed to the logger. Thread-safe: lines from concurrent calls never interleave.
#pragma once

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace atom::server {

// Receives one complete JSON line (without the trailing newline).
using LogSink = std::function<void(std::string_view line)>;

using LogValue = std::variant<std::string, std::int64_t, double, bool>;
using LogField = std::pair<std::string_view, LogValue>;

class Logger {
 public:
  // A null sink writes to stderr.
  explicit Logger(LogSink sink = nullptr);

  void Info(std::string_view event, std::initializer_list<LogField> fields = {});
  void Error(std::string_view event, std::initializer_list<LogField> fields = {});

 private:
  void Write(std::string_view level, std::string_view event, std::initializer_list<LogField> fields);

  LogSink sink_;
  std::mutex mutex_;
};

}  // namespace atom::server
