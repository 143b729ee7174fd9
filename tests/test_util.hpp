// Small helpers shared by the test folders (tests/ is on every test binary's include path).
#pragma once

#include <string>

namespace rigidsweep::test {

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace rigidsweep::test
