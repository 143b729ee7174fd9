// One Gmsh session at a time: Gmsh keeps global state, so callers hold gmsh_mutex() and a
// GmshSession, which initialises a quiet Gmsh and finalises it however the work ends.
#pragma once

#include <cstdio>
#include <mutex>
#include <string>

namespace rigidsweep::gmsh_detail {

std::mutex& gmsh_mutex();

class GmshSession {
public:
  GmshSession();
  ~GmshSession();
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

/// OpenCASCADE's STEP and IGES readers and Gmsh's Blossom matcher print to stdout; the library
/// never prints. Catches what they print while alive (into a temporary file) so that an error can
/// quote it. \pre the caller holds gmsh_mutex() (no other thread prints meanwhile).
class CapturedStdout {
public:
  CapturedStdout();
  ~CapturedStdout();
  CapturedStdout(const CapturedStdout&) = delete;
  CapturedStdout& operator=(const CapturedStdout&) = delete;
  /// The first line that reports an error, without colour codes; "" if none.
  std::string error_line();

private:
  void restore();
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

}  // namespace rigidsweep::gmsh_detail
