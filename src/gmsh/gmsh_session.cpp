#include "gmsh_session.hpp"

#include <gmsh.h>

namespace rigidsweep::gmsh_detail {

std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}

GmshSession::GmshSession() {
  gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::option::setNumber("General.Verbosity", 0);
}

GmshSession::~GmshSession() {
  try {
    gmsh::finalize();
  } catch (...) {
    // Nothing sensible to do while unwinding.
  }
}

}  // namespace rigidsweep::gmsh_detail
