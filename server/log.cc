#include "server/log.h"

#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace atom::server {

Logger::Logger(LogSink sink) : sink_(std::move(sink)) {}

void Logger::Info(std::string_view event, std::initializer_list<LogField> fields) { Write("info", event, fields); }

void Logger::Warn(std::string_view event, std::initializer_list<LogField> fields) { Write("warning", event, fields); }

void Logger::Error(std::string_view event, std::initializer_list<LogField> fields) { Write("error", event, fields); }

void Logger::Write(std::string_view level, std::string_view event, std::initializer_list<LogField> fields) {
  nlohmann::ordered_json line;
  line["ts"] = absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(), absl::UTCTimeZone());
  line["level"] = level;
  line["event"] = event;
  for (const auto& [key, value] : fields) {
    std::visit([&line, key = std::string(key)](const auto& v) { line[key] = v; }, value);
  }
  // Invalid UTF-8 from a client (labels, ids) is replaced rather than thrown on.
  const std::string text = line.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  std::lock_guard<std::mutex> lock(mutex_);
  if (sink_) {
    sink_(text);
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
    std::fflush(stderr);
  }
}

bool LineBudget::Admit(std::int64_t* suppressed) {
  const std::int64_t now =
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  std::lock_guard<std::mutex> lock(mutex_);
  *suppressed = 0;
  if (now != window_) {
    window_ = now;
    admitted_ = 0;
  }
  if (admitted_ >= per_second_) {
    ++refused_;
    return false;
  }
  ++admitted_;
  *suppressed = refused_;
  refused_ = 0;
  return true;
}

}  // namespace atom::server
