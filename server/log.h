// Structured logs of atomd: one JSON object per line, e.g.
//   {"ts":"2024-05-01T12:00:00.123Z","level":"info","event":"env_created","env_id":"env-…",…}
// Events: server_started / server_stopping / server_stopped, insecure_listen (a warning),
// env_created / env_closed / env_reclaimed, session_created / session_closed /
// session_reclaimed, protobuf (protobuf's own diagnostics), and rpc_error (one per failed
// call: method, code, message, peer; at most kRpcErrorLinesPerSecond a second, the rest counted
// in an rpc_errors_suppressed line). Secrets (the bearer token, TLS keys) are never passed to
// the logger. Thread-safe: lines from concurrent calls never interleave.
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
  void Warn(std::string_view event, std::initializer_list<LogField> fields = {});
  void Error(std::string_view event, std::initializer_list<LogField> fields = {});

 private:
  void Write(std::string_view level, std::string_view event, std::initializer_list<LogField> fields);

  LogSink sink_;
  std::mutex mutex_;
};

// A budget of log lines per one-second window, so that a flood of rejected calls cannot flood
// the log: Admit() is true for the first `per_second` lines of a window; the lines refused are
// counted, and TakeSuppressed() hands that count over once per window.
class LineBudget {
 public:
  explicit LineBudget(int per_second) : per_second_(per_second) {}
  // True: write the line. `suppressed` (out): lines refused in the previous window(s), reported
  // once by the first admitted line of a new window (0 otherwise).
  bool Admit(std::int64_t* suppressed);

 private:
  const int per_second_;
  std::mutex mutex_;
  std::int64_t window_ = -1;  // whole seconds of the steady clock
  int admitted_ = 0;
  std::int64_t refused_ = 0;
};

inline constexpr int kRpcErrorLinesPerSecond = 50;

}  // namespace atom::server
