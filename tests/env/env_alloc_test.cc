// Env::Step must not allocate (the hot loop of RL clients and of atom-bench). This binary
// replaces the global operator new to count allocations; it holds only this test.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "env/env.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace atom::env {
namespace {

TEST(EnvAllocationTest, StepDoesNotAllocate) {
  for (const char* name : {"exchange", "corridor", "doorway"}) {
    absl::StatusOr<Env> env = MakeEnv(name);
    ASSERT_TRUE(env.ok()) << env.status();
    for (int round = 0; round < env->Spec().num_rounds; ++round) {
      ASSERT_TRUE(env->Reset(1, {.round = round}).ok());
      const Vec2 goal = env->observation().agents[env->Spec().robot].goal;
      // Warm-up step (Box2D's block allocator may fetch its first chunks for new contacts).
      ASSERT_TRUE(env->Step(Vec2(0, 0)).ok());
      const long before = g_allocations.load();
      while (!env->episode_over()) {
        const Vec2 p = env->observation().agents[env->Spec().robot].position;
        absl::StatusOr<StepResult> s = env->Step(Vec2((goal - p).normalized()));
        ASSERT_TRUE(s.ok());
      }
      EXPECT_EQ(g_allocations.load() - before, 0) << name << " round " << round;
    }
  }
}

}  // namespace
}  // namespace atom::env
