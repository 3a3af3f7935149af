// VectorEnv::Step allocates nothing in steps where no env resets (tests/testing/
// allocation_counter.h counts every malloc in this binary; it holds only this test). As for
// Env::Step, Box2D's block allocator may fetch a 16 KiB chunk for a new kind of contact.
#include <box2d/b2_block_allocator.h>
#include <gtest/gtest.h>

#include <vector>

#include "env/scenario_loader.h"
#include "env/vector_env.h"
#include "tests/testing/allocation_counter.h"

namespace atom::env {
namespace {

constexpr std::size_t kBox2dChunkBytes = 16 * 1024;  // Box2D 2.4.1's b2_chunkSize

TEST(VectorEnvAllocationTest, StepDoesNotAllocate) {
  testing::WatchAllocationSize(kBox2dChunkBytes);
  for (const std::string& name : BuiltinScenarioNames()) {
    for (int threads : {1, 2}) {
      absl::StatusOr<ScenarioSpec> spec = LoadScenario(name);
      ASSERT_TRUE(spec.ok());
      const int n = 16;
      absl::StatusOr<VectorEnv> vec = VectorEnv::Create(*spec, {.num_envs = n, .threads = threads});
      ASSERT_TRUE(vec.ok()) << vec.status();
      ASSERT_TRUE(vec->Reset(0).ok());
      std::vector<double> actions(2 * n, 0.0);
      for (int i = 0; i < n; ++i) actions[2 * i] = 0.01 * i;  // barely moving: no env ends
      ASSERT_TRUE(vec->Step(actions).ok());                   // warm-up
      const long before = testing::Allocations();
      const long chunks_before = testing::WatchedAllocations();
      for (int t = 0; t < 5; ++t) {
        absl::StatusOr<const VectorBatch*> b = vec->Step(actions);
        ASSERT_TRUE(b.ok());
        for (int i = 0; i < n; ++i) ASSERT_EQ((*b)->autoreset[i], 0) << "an env ended: the test needs longer rounds";
      }
      const long chunks = testing::WatchedAllocations() - chunks_before;
      EXPECT_EQ(testing::Allocations() - before, chunks) << name << " threads " << threads;
      EXPECT_LE(chunks, n * b2_blockSizeCount);
    }
  }
}

}  // namespace
}  // namespace atom::env
