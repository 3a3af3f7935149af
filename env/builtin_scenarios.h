// The built-in scenario files, embedded at build time (generated builtin_scenarios.cc).
// Internal to env/: use BuiltinScenarioText / LoadScenario (env/scenario_loader.h).
#pragma once

#include <cstddef>

namespace atom::env::internal {

struct EmbeddedFile {
  const char* name;           // file stem, e.g. "exchange"
  const unsigned char* data;  // the file's bytes (followed by a NUL not counted in size)
  std::size_t size;
};

extern const EmbeddedFile kEmbeddedScenarios[];
extern const std::size_t kNumEmbeddedScenarios;

}  // namespace atom::env::internal
