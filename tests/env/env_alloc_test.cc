// Env::Step must not allocate (the hot loop of RL clients and of atom-bench). This binary
// counts every malloc (tests/testing/allocation_counter.h); it holds only this test.
//
// The one allocation Step may make is not ours: Box2D's block allocator fetches a 16 KiB chunk
// the first time an episode needs a block of some size class (a contact of a new kind). Every
// Reset rebuilds the b2World (determinism), so this recurs per episode, at most once per class.
#include <box2d/b2_block_allocator.h>
#include <gtest/gtest.h>

#include "env/env.h"
#include "env/scenario_loader.h"
#include "tests/testing/allocation_counter.h"

namespace atom::env {
namespace {

// Box2D 2.4.1's b2_chunkSize (b2_block_allocator.cpp; not in its header).
constexpr std::size_t kBox2dChunkBytes = 16 * 1024;

TEST(EnvAllocationTest, StepDoesNotAllocate) {
  testing::WatchAllocationSize(kBox2dChunkBytes);
  for (const std::string& name : BuiltinScenarioNames()) {
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok()) << env.status();
    for (int round = 0; round < env->Spec().num_rounds; ++round) {
      ASSERT_TRUE(env->Reset(1, {.round = round}).ok());
      const Vec2 goal = env->observation().agents[env->Spec().robot].goal;
      // Warm-up step (Box2D's block allocator may fetch its first chunks for new contacts).
      ASSERT_TRUE(env->Step(Vec2(0, 0)).ok());
      const long before = testing::Allocations();
      const long chunks_before = testing::WatchedAllocations();
      while (!env->episode_over()) {
        const Vec2 p = env->observation().agents[env->Spec().robot].position;
        absl::StatusOr<StepResult> s = env->Step(Vec2((goal - p).normalized()));
        ASSERT_TRUE(s.ok());
      }
      const long chunks = testing::WatchedAllocations() - chunks_before;
      EXPECT_EQ(testing::Allocations() - before, chunks)
          << name << " round " << round << ": allocations other than Box2D's block-allocator chunks";
      EXPECT_LE(chunks, b2_blockSizeCount) << name << " round " << round;
    }
  }
}

}  // namespace
}  // namespace atom::env
