// The scenario files embedded at build time: the built-in set env/scenarios/*.textproto (the
// generated builtin_scenarios.cc defines kEmbeddedScenarios) and the files a binary adds with
// atom_embed_scenarios (env/CMakeLists.txt; e.g. the tests' fixture scenarios), whose generated
// source registers them during static initialisation.
// Internal to env/: use BuiltinScenarioNames / BuiltinScenarioText / LoadScenario (env/scenario_loader.h).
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

// Adds `count` files (which live as long as the program) to the built-in set; returns true.
// Aborts with a message on a name that is already in the set.
bool RegisterEmbeddedScenarios(const EmbeddedFile* files, std::size_t count);

}  // namespace atom::env::internal
