// Peak resident memory of this process, for the benchmarks' reports; private to the build.
#pragma once

#include <sys/resource.h>

namespace rigidsweep::util {

/// Peak resident set size so far, MiB (getrusage's ru_maxrss, which Linux gives in KiB).
inline double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace rigidsweep::util
