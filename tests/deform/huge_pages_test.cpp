// The huge-page allocation helpers (src/deform/huge_pages.hpp): they must behave as malloc does,
// whatever pages the kernel gives, and SuiteSparse must allocate through them once a factor exists.
#include "../../src/deform/huge_pages.hpp"

#include <SuiteSparse_config.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <rigidsweep/deform/factor.hpp>

namespace {

using rigidsweep::detail::huge_malloc;
using rigidsweep::detail::huge_page_min_bytes;
using rigidsweep::detail::HugeVector;

TEST(HugePages, LargeBlocksAre2MiBAlignedAndUsable) {
  for (std::size_t bytes : {huge_page_min_bytes, 3 * huge_page_min_bytes + 17, std::size_t{9} << 20}) {
    auto* p = static_cast<unsigned char*>(huge_malloc(bytes));
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % (std::uintptr_t{2} << 20), 0u) << bytes;
    std::memset(p, 0xab, bytes);
    EXPECT_EQ(p[0], 0xab);
    EXPECT_EQ(p[bytes - 1], 0xab);
    std::free(p);
  }
  void* small = huge_malloc(100);  // below the minimum: plain malloc
  ASSERT_NE(small, nullptr);
  std::free(small);
}

TEST(HugePages, VectorsKeepTheirValuesThroughGrowthAndCopies) {
  HugeVector<double> v(std::size_t{1} << 20);  // 8 MiB
  std::iota(v.begin(), v.end(), 0.0);
  for (int k = 0; k < 1000; ++k) v.push_back(-1.0);  // reallocates
  const HugeVector<double> w = v;
  ASSERT_EQ(w.size(), (std::size_t{1} << 20) + 1000);
  EXPECT_EQ(w[12345], 12345.0);
  EXPECT_EQ(w[(std::size_t{1} << 20) - 1], static_cast<double>((std::size_t{1} << 20) - 1));
  EXPECT_EQ(w.back(), -1.0);
  EXPECT_EQ(w, v);
}

TEST(HugePages, SuiteSparseAllocatesThroughThemOnceAFactorExists) {
  const rigidsweep::SparseFactor factor;  // installs the functions (once per process)
  EXPECT_NE(SuiteSparse_config.malloc_func, static_cast<void* (*)(std::size_t)>(std::malloc));
  EXPECT_NE(SuiteSparse_config.calloc_func, static_cast<void* (*)(std::size_t, std::size_t)>(std::calloc));
  EXPECT_EQ(SuiteSparse_config.free_func, static_cast<void (*)(void*)>(std::free));
  // calloc zeroes, realloc keeps the contents, malloc of a large block is 2 MiB aligned.
  const std::size_t n = (std::size_t{3} << 20) / sizeof(int);
  auto* a = static_cast<int*>(SuiteSparse_config.calloc_func(n, sizeof(int)));
  ASSERT_NE(a, nullptr);
  bool zero = true;
  for (std::size_t i = 0; i < n; ++i) zero = zero && a[i] == 0;
  EXPECT_TRUE(zero);
  for (std::size_t i = 0; i < n; ++i) a[i] = static_cast<int>(i);
  a = static_cast<int*>(SuiteSparse_config.realloc_func(a, 2 * n * sizeof(int)));
  ASSERT_NE(a, nullptr);
  bool kept = true;
  for (std::size_t i = 0; i < n; ++i) kept = kept && a[i] == static_cast<int>(i);
  EXPECT_TRUE(kept);
  SuiteSparse_config.free_func(a);
  void* b = SuiteSparse_config.malloc_func(std::size_t{5} << 20);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b) % (std::uintptr_t{2} << 20), 0u);
  SuiteSparse_config.free_func(b);
}

}  // namespace
