#include "huge_pages.hpp"

#include <SuiteSparse_config.h>

#include <cstdint>
#include <cstring>
#include <mutex>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace rigidsweep::detail {
namespace {

constexpr std::size_t huge_page = std::size_t{2} << 20;

void* suitesparse_malloc(std::size_t bytes) {
  return huge_malloc(bytes);
}

void* suitesparse_calloc(std::size_t count, std::size_t size) {
  if (size != 0 && count > static_cast<std::size_t>(-1) / size) return nullptr;
  const std::size_t bytes = count * size;
  if (bytes < huge_page_min_bytes) return std::calloc(count, size);
  void* p = huge_malloc(bytes);
  if (p) std::memset(p, 0, bytes);  // on huge pages: one fault per 2 MiB, not 512
  return p;
}

void* suitesparse_realloc(void* p, std::size_t bytes) {
  void* q = std::realloc(p, bytes);
  if (q) advise_huge_pages(q, bytes);  // the part not yet touched gets huge pages
  return q;
}

}  // namespace

void advise_huge_pages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (!p || bytes < huge_page_min_bytes) return;
  const auto lo = (reinterpret_cast<std::uintptr_t>(p) + huge_page - 1) & ~(huge_page - 1);
  const auto hi = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge_page - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // a hint: errors ignored
#else
  (void)p;
  (void)bytes;
#endif
}

void* huge_malloc(std::size_t bytes) noexcept {
  if (bytes < huge_page_min_bytes) return std::malloc(bytes);
  const std::size_t rounded = (bytes + huge_page - 1) & ~(huge_page - 1);
  void* p = std::aligned_alloc(huge_page, rounded);
  if (!p) return std::malloc(bytes);
  advise_huge_pages(p, rounded);
  return p;
}

void use_huge_pages_in_suitesparse() noexcept {
  static std::once_flag once;
  std::call_once(once, [] {
    SuiteSparse_config_struct& c = SuiteSparse_config;
    using M = void* (*)(std::size_t);
    using C = void* (*)(std::size_t, std::size_t);
    using R = void* (*)(void*, std::size_t);
    if (c.malloc_func != static_cast<M>(std::malloc) || c.calloc_func != static_cast<C>(std::calloc) ||
        c.realloc_func != static_cast<R>(std::realloc))
      return;
    c.malloc_func = suitesparse_malloc;
    c.calloc_func = suitesparse_calloc;
    c.realloc_func = suitesparse_realloc;  // free_func stays free: every block above is free()able
  });
}

}  // namespace rigidsweep::detail
