// Shared helpers of the libFuzzer targets (tests/fuzz/README in the top README's "Sanitizers
// and fuzzing" section). A target must never crash, leak, trip a sanitizer or abort on any
// input: every input is either refused with a status or accepted.
#pragma once

#include <cstdint>
#include <optional>

#include "absl/status/statusor.h"
#include "env/env.h"
#include "google/protobuf/stubs/logging.h"

namespace atom::fuzz {

// Silences protobuf's own log lines (invalid UTF-8 in a string field, ...): a parse failure
// is an ordinary outcome here, and the lines slow the fuzzer down. Call from
// LLVMFuzzerInitialize.
inline void QuietProtobuf() {
  google::protobuf::SetLogHandler(nullptr);  // nullptr: discard
}

// Whether an accepted scenario is small enough to build and step inside a fuzz iteration
// (the cost of big but legal scenarios is the server's admission problem, not a crash).
inline bool CheapToRun(const env::ScenarioSpec& spec) {
  return spec.num_agents() <= 16 && spec.num_rounds() <= 64 && spec.physics_substeps <= 32;
}

// Builds an accepted scenario, resets it and takes a few steps with `velocity`: the env
// code a CreateEnv + Reset + Step sequence reaches with this scenario.
inline void Exercise(env::ScenarioSpec spec, std::optional<std::uint64_t> seed) {
  if (!CheapToRun(spec)) return;
  absl::StatusOr<env::Env> env = env::Env::Create(std::move(spec));
  if (!env.ok()) return;
  (void)env->Spec();
  (void)env->MakeScene(10);
  if (!env->Reset(seed).ok()) return;
  for (int i = 0; i < 3; ++i) {
    if (!env->Step(Vec2(0.3, -0.1)).ok()) break;
  }
}

}  // namespace atom::fuzz
