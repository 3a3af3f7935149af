// VectorEnv: N environments of one scenario stepped as one batch — the hot loop of RL drivers
// (Gymnasium's VectorEnv / EnvPool semantics, in-process; EnvService serves it over gRPC).
//
// Batch layout (struct of arrays, sub-env index i = 0..N-1, row-major):
//   observations [N, D] float32   row i is env i's flat observation (env/env.h layout, D = 3 + 8·M
//                                 for M agents), followed by the prediction block if a predictor
//                                 is attached (below)
//   rewards      [N] float64      terminated, truncated [N] uint8 (0/1)
//   info         round [N], step [N], collisions [N] (robot–human collisions begun in the step),
//                reached_goal [N], autoreset [N] (env i was reset in this call)
//
// Seeds. Reset(seed) seeds env i with seed + i (mod 2^64), Gymnasium's rule, so a batch split
// over several VectorEnvs (or servers) at offsets o gives the same episodes when each part is
// reset with seed + o. Reset() without a seed continues every env's generator; the first Reset
// without any seed uses seed 0 (env i: i). Rounds advance per env exactly as in Env: every
// reset without options (explicit or automatic) starts that env's next round.
//
// Autoreset (Gymnasium 1.x), chosen at creation:
//   kNextStep (Gymnasium's default). An env that ended at step t is reset by the next Step(),
//     whose action for it is ignored: that step returns its reset observation, reward 0, both
//     flags 0 and autoreset 1. Example, an env whose round ends after 2 steps:
//       Reset()  → obs o0 (round r, step 0)
//       Step(a0) → o1, r1, term 0, trunc 0
//       Step(a1) → o2, r2, term 1                  (the episode ended; o2 is its last knot)
//       Step(a2) → o0' (round r+1, step 0), reward 0, term 0, trunc 0, autoreset 1 (a2 unused)
//       Step(a3) → o1' of round r+1 …
//   kSameStep. The env is reset in the very step that ended it: that step returns the reset
//     observation with the ended step's reward and flags, autoreset 1, and the ended episode's
//     last observation and info in the final_* arrays (final_valid[i] = 1). The info arrays
//     (round, step, collisions, reached_goal) then describe the new episode, as Gymnasium's
//     infos do; final_* the ended step, as its final_info does. Same example:
//       Reset()  → o0
//       Step(a0) → o1, r1, term 0
//       Step(a1) → o0' (round r+1, step 0), r2, term 1, autoreset 1, final_observations = o2,
//                  final_round r, final_step 2, final_reached_goal 1
//       Step(a2) → o1' of round r+1 …
//
// Prediction-augmented observations (options.predictor, e.g. "cv", "sf", "atom"). Every env
// gets its own predictor of that kind (its θ̂ persists across the env's rounds, as in the
// closed loop); game predictors start from the scenario's belief priors when every agent has
// one and predictor_config sets no priors (atom-bench's rule). After each reset and step the
// env's joint state is observed and each human's predicted positions at knots 1..H
// (H = prediction_horizon) are appended to the row: for every human h in scenario order (the
// robot skipped), for k = 1..H: px, py — D grows by 2·H·(M−1).
// A failed prediction (the solver gave up) repeats the human's observed position and counts in
// prediction_failures.
//
// Threads. The batch is split over options.threads (a fork-join ThreadPool; env i writes only
// row i), so results are bit-identical for every thread count and equal to N separate Envs
// stepped with the same actions. Step() allocates nothing once every env has run an episode
// step, except in envs that reset during it (the Box2D world is rebuilt per episode) and in
// attached predictors.
//
// Errors are atomic: a wrong action count or a non-finite action anywhere refuses the whole
// batch (INVALID_ARGUMENT naming the env and field) and no env advances; FAILED_PRECONDITION
// before the first Reset.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "atom/predictors.h"
#include "env/env.h"

namespace atom::env {

inline constexpr int kMaxVectorEnvs = 4096;

enum class AutoresetMode { kNextStep, kSameStep };
std::string_view AutoresetModeName(AutoresetMode mode);  // "next_step", "same_step"

struct VectorEnvOptions {
  int num_envs = 1;  // 1..kMaxVectorEnvs
  int threads = 1;   // >= 1; 1 steps on the caller's thread
  AutoresetMode autoreset_mode = AutoresetMode::kNextStep;
  // Prediction-augmented observations: "" (none) or a PredictorKinds() name.
  std::string predictor;
  int prediction_horizon = 0;  // H, 1..kMaxHorizon when a predictor is set, else 0
  PredictorConfig predictor_config;
};

struct VectorBatch {
  int num_envs = 0;
  int observation_size = 0;         // D: the base observation plus the prediction block
  std::vector<float> observations;  // [N, D]
  std::vector<double> rewards;      // [N]
  std::vector<std::uint8_t> terminated, truncated, reached_goal, autoreset;  // [N]
  std::vector<std::int32_t> round, step, collisions;                         // [N]
  // kSameStep only (kept zero otherwise): the ended episodes' last observation and info, valid
  // in the rows where final_valid is 1 (the other rows keep older values).
  std::vector<std::uint8_t> final_valid, final_reached_goal;            // [N]
  std::vector<float> final_observations;                                // [N, D]
  std::vector<std::int32_t> final_round, final_step, final_collisions;  // [N]
  std::int64_t prediction_failures = 0;                                 // since creation, over every env
};

class VectorEnv {
 public:
  // Validates the scenario and the options and builds N envs; call Reset() next.
  static absl::StatusOr<VectorEnv> Create(const ScenarioSpec& scenario, const VectorEnvOptions& options);

  VectorEnv(VectorEnv&&) noexcept;
  VectorEnv& operator=(VectorEnv&&) noexcept;
  ~VectorEnv();

  int num_envs() const;
  const VectorEnvOptions& options() const;
  // The single env's spec (observation_size is the base size; see observation_size()).
  const EnvSpec& single_spec() const;
  int observation_size() const;  // D
  int prediction_size() const;   // 2·H·(M−1), 0 without a predictor

  // Resets every env (options apply to all: a round, or restart). The batch's rewards and
  // flags are zero, autoreset 0.
  absl::StatusOr<const VectorBatch*> Reset(std::optional<std::uint64_t> seed = std::nullopt,
                                           const ResetOptions& options = {});
  // actions: [N, 2] row-major (vx, vy) per env, m/s.
  absl::StatusOr<const VectorBatch*> Step(absl::Span<const double> actions);

  const VectorBatch& batch() const;
  const Env& env(int i) const;

 private:
  struct State;
  explicit VectorEnv(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace atom::env
