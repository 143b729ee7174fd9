#pragma once
// The CAD sweep's plain data (docs/CAD_SWEEP.md): the B-rep topology of the volumes of a STEP,
// IGES or BREP file, what the user may choose per volume, and which faces of each volume are its
// source, target and linking faces. Reading the geometry and meshing it need the Gmsh SDK
// (sweep/cad_sweep.hpp, optional GPL module); the classification here is pure topology (MIT).
#include <filesystem>
#include <map>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/mesh/types.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// One curve of a face's boundary loop and the direction the loop runs along it.
struct CadLoopCurve {
  int curve = 0;
  bool reversed = false;
  bool operator==(const CadLoopCurve&) const = default;
};
using CadLoop = std::vector<CadLoopCurve>;

struct CadCurve {
  int tag = 0;
  int start_vertex = 0;  ///< CAD vertex at the start of the curve's own parametrisation (0: none)
  int end_vertex = 0;
  double length = 0.0;
  std::string type;  ///< the kernel's curve type ("Line", "Circle", "BSpline", ...)
};

struct CadFace {
  int tag = 0;
  std::string name;  ///< from the file's labels, else "surface_<tag>"
  std::string type;  ///< the kernel's surface type ("Plane", "Cylinder", "BSplineSurface", ...)
  /// Boundary loops, each chained head to tail in the face's orientation; curves of zero length
  /// (the pole of a spherical cap) are left out.
  std::vector<CadLoop> loops;
  double area = 0.0;
};

struct CadVolume {
  int tag = 0;
  std::string name;  ///< from the file's labels, else "volume_<tag>"
  std::vector<int> faces;
};

/// The volumes of a model after import (and, with several volumes, after making them conformal:
/// faces between two volumes appear once and are listed by both).
struct CadTopology {
  std::string file;
  std::vector<CadVolume> volumes;
  std::map<int, CadFace> faces;
  std::map<int, CadCurve> curves;
  double model_size = 0.0;  ///< bounding-box diagonal of the model
};

/// A linking face seen from its volume: its loop split into four logical sides. `bottom` runs on
/// the source's boundary (or the band below) and `top` on the target's (or the band above), both
/// in the loop's direction; `right` leads
/// from the end of `bottom` to the start of `top`, `left` from the end of `top` back to the start
/// of `bottom`. A periodic face (a cylinder's side) has its seam as both `left` and `right`.
struct LinkingFace {
  int face = 0;
  CadLoop bottom, right, top, left;
  /// 0 for a face that starts on the source; k for one that starts on the top of a band k − 1
  /// face, when the sides are several faces stacked along the sweep (a pipe along a line, an arc
  /// and a line). A band's faces go round the whole section; the last band ends on the target.
  int band = 0;
};

/// The user's choice for one volume (all optional): faces by tag ("12") or by name.
struct CadVolumeChoice {
  std::string source;
  std::string target;
  Index layers = 0;  ///< 0: from the element size along the sweep
};

/// What the classification found for one volume.
struct CadVolumeClass {
  int volume = 0;
  std::string name;
  bool sweepable = false;
  /// Why not, naming the faces (empty when sweepable).
  std::string reason;
  int source = 0;
  int target = 0;
  std::vector<LinkingFace> linking;
  bool chosen_by_user = false;
  /// Source/target pairs that would work (unordered); > 1 means the choice was made by preference.
  int candidates = 0;
};

/// Finds, per volume, a source/target pair whose every other face is a linking face: one loop of
/// four logical sides, the bottom on the source's boundary, the top on the target's (Cubit's
/// sweep without source and target given). The user's choice wins when given. Among several
/// pairs the preference is: caps that are not simple four-sided faces, then the pair that agrees
/// with the volume's already classified neighbours at shared faces, then the largest caps.
/// A volume that cannot be swept is returned with sweepable = false and the reason.
/// \throw InvalidInputError for a choice that names a volume or face that does not exist
std::vector<CadVolumeClass> classify_volumes(const CadTopology& topology,
                                             const std::map<std::string, CadVolumeChoice>& choices = {});

/// Checks one source/target pair of a volume. \returns the linking faces, or sets `reason`.
bool check_sweep_pair(const CadTopology& topology, const CadVolume& volume, int source, int target,
                      std::vector<LinkingFace>& linking, std::string& reason);

/// What a CAD sweep is asked to do (the spec's "geometry" form, or a STEP file on the command line).
struct CadSweepSpec {
  std::string file;  ///< .step .stp .iges .igs .brep
  /// Target element size; 0: the model's bounding-box diagonal / 30, refined by curvature.
  double size = 0.0;
  /// Layers of every volume without a choice of its own; 0: from the size along each sweep.
  Index layers = 0;
  /// Per volume (by tag or name).
  std::map<std::string, CadVolumeChoice> volumes;
  ProjectionMethod projection = ProjectionMethod::paper;
  /// automatic: the blend of the end faces corrected by the rings (affine part exact, the rest by a
  /// Laplace solve), and where that folds a volume, every interior layer projected from its ring;
  /// deform: every interior layer projected from its ring. Other methods are refused.
  LayersMethod layers_method = LayersMethod::automatic;
  DeformOptions deform = default_sweep_deform_options();
  UntangleOptions untangle;
  /// Shape optimisation of each volume's projected target face (interior nodes: the cap's boundary
  /// nodes are shared with the linking faces' meshes, so they do not slide here).
  ShapeSpec shape;
  /// hex8, or second order hex20 / hex27 with the mid nodes of boundary edges and faces on the CAD
  /// curves and surfaces (JSON "order" / "element"; docs/CAD_SWEEP.md "Second-order hexes").
  HexElement element = HexElement::hex8;
  /// Read the volumes' names: a STEP file's from its product structure (io/step_structure.hpp,
  /// matched to the volumes by their vertices; Gmsh's labels, whose read grows as N², only when
  /// that is not certain), an IGES file's from Gmsh's labels (docs/CAD_SWEEP.md, "Names without
  /// Gmsh's labels"). Off: every volume is named volume_<tag>; tags, roles and the mesh do not
  /// change. JSON "geometry": {"names": false}.
  bool read_names = true;
};

/// True for the extensions the CAD reader takes: .step .stp .iges .igs .brep (any case).
bool is_cad_file(const std::filesystem::path& path);

/// \throw InvalidInputError naming the key (size, layers, a volume choice)
void check_cad_spec(const CadSweepSpec& spec);

}  // namespace rigidsweep
