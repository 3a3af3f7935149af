// LogLine: a mutex around one write of the whole line to stderr.
#include "clients/bridge/log.h"

#include <cstdio>
#include <mutex>
#include <string>

namespace atom::bridge {

void LogLine(std::string_view message) {
  static std::mutex mutex;
  std::string line = "atom-bridge: ";
  line.append(message);
  line.push_back('\n');
  std::lock_guard<std::mutex> lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace atom::bridge
