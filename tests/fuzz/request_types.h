// The request types of fuzz_requests: an input's first byte (mod kNumRequestTypes) picks the
// message the rest is parsed as. make_seeds writes the corpus with these bytes.
#pragma once

#include <cstdint>

namespace atom::fuzz {

// Append only: the corpus in tests/fuzz/corpus/requests depends on the numbering.
enum RequestType : std::uint8_t {
  kListScenarios,
  kCreateEnv,
  kReset,
  kStep,
  kCloseEnv,
  kRender,
  kCreateVectorEnv,
  kVectorReset,
  kVectorStep,
  kCloseVectorEnv,
  kListPredictors,
  kCreateSession,
  kObserve,
  kCloseSession,
  kPlan,
  kNumRequestTypes
};

}  // namespace atom::fuzz
