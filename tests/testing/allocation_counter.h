// Counts the heap allocations of a test binary, for the "no allocation in the hot loop" tests.
// Include it in exactly one .cc of a test binary: it defines replacement allocation functions.
//
//   const long before = atom::testing::Allocations();
//   ... the code under test ...
//   EXPECT_EQ(atom::testing::Allocations() - before, 0);
//
// What is counted: every malloc, calloc, realloc, posix_memalign and aligned_alloc of the
// process — glibc lets an executable interpose them, forwarding to its __libc_* entry points —
// so Eigen's dynamic matrices (std::malloc, not operator new) are counted as well as operator
// new (libstdc++'s calls malloc). Under AddressSanitizer, which owns malloc, only operator
// new/new[] are counted (replaced here instead).
#pragma once

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace atom::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<long> g_allocations_of_watched_size{0};
inline std::atomic<std::size_t> g_watched_size{0};
inline long Allocations() { return g_allocations.load(std::memory_order_relaxed); }
// Allocations of exactly `size` bytes are also counted apart (WatchedAllocations), to tell a
// library's known pool growth from anything else. malloc-level counting only.
inline void WatchAllocationSize(std::size_t size) { g_watched_size.store(size, std::memory_order_relaxed); }
inline long WatchedAllocations() { return g_allocations_of_watched_size.load(std::memory_order_relaxed); }
inline void CountAllocation(std::size_t size = 0) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size != 0 && size == g_watched_size.load(std::memory_order_relaxed)) {
    g_allocations_of_watched_size.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace atom::testing

#if defined(__SANITIZE_ADDRESS__)
// GCC 12 flags free() of memory from the replaced operator new once both are inlined.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  atom::testing::CountAllocation();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#else
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) {
  atom::testing::CountAllocation(size);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  atom::testing::CountAllocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  atom::testing::CountAllocation();
  return __libc_realloc(p, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  atom::testing::CountAllocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  atom::testing::CountAllocation();
  return __libc_memalign(alignment, size);
}
}  // extern "C"
#endif
