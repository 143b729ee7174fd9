// Reading a CAD model through Gmsh (private to the Gmsh module). The caller holds a GmshSession.
#pragma once

#include <filesystem>
#include <rigidsweep/sweep/cad.hpp>
#include <string>
#include <vector>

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

/// An axis-aligned box (a volume's bounding box).
struct Box3 {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
};

/// The boxes joined where they overlap or come within tol of each other (face, edge or corner
/// contact all join), transitively. \returns the clusters (indices into boxes, ascending), in the
/// order of their smallest index.
std::vector<std::vector<std::size_t>> touching_clusters(const std::vector<Box3>& boxes, double tol);

/// Imports spec.file into a new model and, with several volumes, fragments each cluster of volumes
/// whose boxes touch (touching_clusters), so that touching volumes share faces (keeping the
/// volumes' names). \throw IoError, InvalidInputError
void import_model(const CadSweepSpec& spec, GmshClock& clock);

/// The volumes, faces (loops chained from the curves' end points) and curves of the current model.
CadTopology read_topology(const std::string& file, GmshClock& clock);

}  // namespace rigidsweep::gmsh_detail
