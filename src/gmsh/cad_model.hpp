// Reading a CAD model through Gmsh (private to the Gmsh module). The caller holds a GmshSession.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <rigidsweep/io/step_structure.hpp>
#include <rigidsweep/sweep/cad.hpp>
#include <string>
#include <utility>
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

/// How import_model() names the volumes of a STEP file when spec.read_names is on.
enum class NamesRead {
  automatic,  ///< the file's product structure read by the project (step_structure.hpp), matched
              ///< to the volumes read without labels; Gmsh's labels when that is not certain
  labels,     ///< Gmsh's labels (Geometry.OCCImportLabels 1), as before: slow on large assemblies
};

/// Which path named the volumes, and why when the product structure was not used.
struct ImportNotes {
  enum class Names { none, labels, product_structure } names = Names::none;
  std::string why_labels;  ///< for a STEP file read with labels under NamesRead::automatic
};

/// Imports spec.file into a new model and, with several volumes, fragments each cluster of volumes
/// whose boxes touch (touching_clusters), so that touching volumes share faces (keeping the
/// volumes' names). \throw IoError, InvalidInputError
ImportNotes import_model(const CadSweepSpec& spec, GmshClock& clock, NamesRead how = NamesRead::automatic);

/// The report's note on where the volumes' names came from (docs/CAD_SWEEP.md, "The report").
std::string names_note(const ImportNotes& notes);

/// The names of `volumes` (the current model's, read without labels) from a STEP file's solids,
/// matched by their vertices and face counts (within 1e-7 of the model's size). nullopt, with the
/// reason in `why`, unless every volume matches exactly one solid and every solid one volume, and
/// no two volumes have the same bounding box (Gmsh's own label lookup goes by the box).
std::optional<std::map<int, std::string>> names_by_structure(const StepStructure& structure,
                                                             const std::vector<std::pair<int, int>>& volumes,
                                                             std::string& why);

/// The volumes, faces (loops chained from the curves' end points) and curves of the current model.
CadTopology read_topology(const std::string& file, GmshClock& clock);

}  // namespace rigidsweep::gmsh_detail
