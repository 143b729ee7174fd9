#pragma once
// Transparent huge pages for the large, long-lived buffers of a solve. On this kind of machine
// (a VM, THP in "madvise" mode) every 4 KiB page touched for the first time costs a trap into the
// hypervisor, and the factor's and the solve's random reads miss the TLB: asking for 2 MiB pages
// shortens whole solves (measured in docs/BENCHMARKS.md; docs/DEFORM.md, "Huge pages"). Only a hint: where
// the kernel has no huge page to give, or is not Linux, memory is what malloc gives. Internal to src/deform.
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace rigidsweep::detail {

/// Blocks below this stay ordinary malloc memory.
inline constexpr std::size_t huge_page_min_bytes = std::size_t{1} << 20;

/// malloc for large blocks: 2 MiB aligned and advised for huge pages; release with std::free.
void* huge_malloc(std::size_t bytes) noexcept;

/// Asks for huge pages on the 2 MiB-aligned part of [p, p + bytes) (no-op below the minimum).
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

/// Makes SuiteSparse (CHOLMOD's factors and workspaces) allocate through huge_malloc: once per
/// process, and only while SuiteSparse_config still holds the C library's own functions, so an
/// allocator the application installed is left alone. Thread-safe.
void use_huge_pages_in_suitesparse() noexcept;

template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n == 0) return nullptr;  // malloc(0) may return null, which is not a failure here
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    void* p = huge_malloc(n * sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { std::free(p); }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace rigidsweep::detail
