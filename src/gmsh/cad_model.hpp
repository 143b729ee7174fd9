// Reading a CAD model through Gmsh (private to the Gmsh module). The caller holds a GmshSession.
#pragma once

#include <filesystem>
#include <rigidsweep/sweep/cad.hpp>
#include <string>

#include "util/stopwatch.hpp"

namespace rigidsweep::gmsh_detail {

/// Adds up the time spent inside Gmsh calls.
struct GmshClock {
  double seconds = 0.0;
  template <class F>
  void time(F&& f) {
    const util::Stopwatch w;
    f();
    seconds += w.seconds();
  }
  Vec3 curve_point(int curve, double t);
};

std::string lower_extension(const std::filesystem::path& p);
/// The last part of a Gmsh entity label ("Shapes/.../rod" -> "rod"); "" for OCC's placeholders.
std::string leaf_name(const std::string& label);

/// Imports spec.file into a new model and, with several volumes, fragments them so that touching
/// volumes share faces (keeping the volumes' names). \throw IoError, InvalidInputError
void import_model(const CadSweepSpec& spec, GmshClock& clock);

/// The volumes, faces (loops chained from the curves' end points) and curves of the current model.
CadTopology read_topology(const std::string& file, GmshClock& clock);

}  // namespace rigidsweep::gmsh_detail
