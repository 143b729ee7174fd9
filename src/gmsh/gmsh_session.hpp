// One Gmsh session at a time: Gmsh keeps global state, so callers hold gmsh_mutex() and a
// GmshSession, which initialises a quiet Gmsh and finalises it however the work ends.
#pragma once

#include <mutex>

namespace rigidsweep::gmsh_detail {

std::mutex& gmsh_mutex();

class GmshSession {
public:
  GmshSession();
  ~GmshSession();
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

}  // namespace rigidsweep::gmsh_detail
