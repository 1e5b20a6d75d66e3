// The shared allocation counter sees every form of operator new, and each is paired with
// its own delete (under AddressSanitizer a form left to the runtime is an alloc-dealloc
// mismatch; the per-module copies this replaced missed the nothrow and aligned forms).
#include "alloc_counter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <new>
#include <numeric>
#include <vector>

namespace m4face::alloc_counter {
namespace {

struct alignas(64) Wide {
  float lanes[16];
};

// The pointer escapes, so that the compiler may not omit the new-expression (which it is
// allowed to when the memory is never seen).
void* volatile g_sink = nullptr;
template <typename T>
T* kept(T* p) {
  g_sink = p;
  return p;
}

template <typename F>
long allocations_in(F&& f) {
  const long before = allocations();
  f();
  return allocations() - before;
}

TEST(AllocCounter, PlainAndArrayNewAreCounted) {
  EXPECT_EQ(allocations_in([] { delete kept(new int(1)); }), 1);
  EXPECT_EQ(allocations_in([] { delete[] kept(new int[7]); }), 1);
}

TEST(AllocCounter, NothrowNewIsCounted) {
  EXPECT_EQ(allocations_in([] { delete kept(new (std::nothrow) int(1)); }), 1);
  EXPECT_EQ(allocations_in([] { ::operator delete(kept(::operator new(8, std::nothrow))); }), 1);
  EXPECT_EQ(allocations_in([] { delete[] kept(new (std::nothrow) int[7]); }), 1);
}

TEST(AllocCounter, AlignedNewIsCountedAndAligned) {
  Wide* seen = nullptr;
  EXPECT_EQ(allocations_in([&] {
              auto w = std::make_unique<Wide>();
              seen = kept(w.get());
              EXPECT_EQ(reinterpret_cast<std::uintptr_t>(w.get()) % 64, 0u);
            }),
            1);
  EXPECT_NE(seen, nullptr);
  EXPECT_EQ(allocations_in([] {
              Wide* a = kept(new Wide[3]);
              EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % 64, 0u);
              delete[] a;
            }),
            1);
  EXPECT_EQ(allocations_in([] { delete kept(new (std::nothrow) Wide); }), 1);
}

TEST(AllocCounter, StableSortTemporaryBufferIsCounted) {
  // std::stable_sort takes its buffer with the nothrow new and gives it back with the plain
  // delete: the pairing that tripped AddressSanitizer (Design.* and Overrides.*).
  std::vector<int> v(1000);
  std::iota(v.rbegin(), v.rend(), 0);
  EXPECT_GE(allocations_in([&] { std::stable_sort(v.begin(), v.end()); }), 1);
  EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));
}

TEST(AllocCounter, NoAllocationNoCount) {
  int x = 0;
  EXPECT_EQ(allocations_in([&] { x += 1; }), 0);
  EXPECT_EQ(x, 1);
}

}  // namespace
}  // namespace m4face::alloc_counter
