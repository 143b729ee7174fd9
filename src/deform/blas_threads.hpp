#pragma once
// OpenBLAS's thread count held for a scope (looked up at run time: any other BLAS, or none, is
// left alone). CHOLMOD's supernodal kernels call BLAS on small blocks; OpenBLAS threads spinning
// next to the deformer's own OpenMP threads slowed whole runs (measured in docs/BENCHMARKS.md).
// Internal to src/deform.
#include <dlfcn.h>

namespace rigidsweep::detail {

class BlasThreads {
public:
  /// Sets n threads until destruction, then restores the previous count; n <= 0 does nothing,
  /// and so does a guard nested in one that already set n.
  explicit BlasThreads(int n) {
    if (n <= 0 || !api().set || !api().get) return;
    previous_ = api().get();
    if (previous_ != n)
      api().set(n);
    else
      previous_ = 0;
  }
  ~BlasThreads() {
    if (previous_ > 0) api().set(previous_);
  }
  BlasThreads(const BlasThreads&) = delete;
  BlasThreads& operator=(const BlasThreads&) = delete;

private:
  struct Api {
    void (*set)(int) = nullptr;
    int (*get)() = nullptr;
  };
  static const Api& api() {
    static const Api a = [] {
      Api r;
      r.set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
      r.get = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
      return r;
    }();
    return a;
  }
  int previous_ = 0;
};

}  // namespace rigidsweep::detail
