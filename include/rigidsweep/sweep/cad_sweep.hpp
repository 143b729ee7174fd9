#pragma once
// The CAD sweep (docs/CAD_SWEEP.md): a STEP, IGES or BREP file in, a conformal all-hex mesh out,
// each volume swept from a source face to a target face found automatically. Needs the optional
// Gmsh module (`rigidsweep_gmsh`, GPL; present when RIGIDSWEEP_HAVE_GMSH is defined): Gmsh's
// OpenCASCADE kernel reads the file and answers the geometric queries, and meshes the source faces.
#include <array>
#include <filesystem>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/sweep/cad.hpp>
#include <rigidsweep/sweep/high_order.hpp>
#include <rigidsweep/sweep/projection.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// The model read and classified, before meshing.
struct CadClassification {
  CadTopology topology;
  std::vector<CadVolumeClass> volumes;  ///< in topology.volumes order
  std::vector<Index> layers;            ///< per volume, after the layer counts are made to agree
  double size = 0.0;                    ///< the element size used (given or automatic)
  double import_seconds = 0.0;          ///< import, and making the volumes conformal
  double classify_seconds = 0.0;
  /// From reading the file: where the volumes' names came from (the product structure, Gmsh's
  /// labels and why, or none); sweep_cad() puts them first in its result's notes.
  std::vector<std::string> notes;
};

struct CadVolumeReport {
  CadVolumeClass classification;
  Index source_quads = 0;
  Index layers = 0;
  Index hexes = 0;
  /// Where the source mesh came from: "meshed" (Gmsh), or "target of <volume>" in a stack.
  std::string source_mesh;
  StageReport projection;  ///< the projection of the source mesh onto the target face
  double min_scaled_jacobian = 0.0;
  Index worst_hex = -1;  ///< index into the whole mesh
  /// Per hex layer 0 .. layers-1 of this volume (docs/CAD_SWEEP.md "Layer quality").
  std::vector<double> per_layer_min_sj, per_layer_mean_sj;
  /// The caps' own minimum planar scaled Jacobian (each flattened onto its best-fit plane).
  double source_face_min_planar_sj = 0.0, end_face_min_planar_sj = 0.0;
  /// Every interior layer's min SJ >= min(layer 0, last layer) - 0.02.
  bool interior_layers_ok = true;
  Index worst_interior_layer = -1;
  std::vector<std::string> notes;
};

struct CadSweepTimes {
  double import = 0.0;  ///< reading the file, making volumes conformal, topology
  double classify = 0.0;
  double surface_meshing = 0.0;  ///< the source faces (Gmsh)
  double linking = 0.0;          ///< curves and linking faces (rings on the CAD surfaces)
  double projection = 0.0;       ///< target faces: projection and placing on the CAD face
  double layers = 0.0;           ///< interior layers
  double assembly = 0.0;         ///< hexes and groups
  double check = 0.0;            ///< the scaled Jacobian of every hex
  double in_gmsh = 0.0;          ///< of all the above, the time spent inside Gmsh calls
  double total = 0.0;
};

struct CadSweepResult {
  HexMesh mesh;  ///< blocks = volumes (block_names), groups per CAD face and per volume
  /// Per mesh.surfaces entry: the CAD face it lies on, or 0 for the per-volume groups
  /// (<volume>_source, <volume>_target, <volume>_side).
  std::vector<int> surface_face;
  CadClassification classification;
  std::vector<CadVolumeReport> volumes;
  CadSweepTimes times;
  std::vector<std::string> notes;
  HighOrderReport high_order;  ///< CadSweepSpec::element hex20 / hex27: how the mid nodes were placed
};

/// A coarse triangulation of one CAD face, to show the model before it is meshed (serve).
struct CadFaceTriangulation {
  int face = 0;                                 ///< the face's tag (as in CadTopology::faces)
  std::vector<Vec3> points;                     ///< on the face (Gmsh's 2-D mesh nodes)
  std::vector<std::array<Index, 3>> triangles;  ///< into points
};

/// Every face of a model, triangulated for display.
struct CadPreview {
  std::vector<CadFaceTriangulation> faces;                ///< one per face of the model, in tag order
  Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();  ///< the model's bounding box (Gmsh's)
  double size = 0.0;                                      ///< the element size asked of Gmsh
};

/// Imports spec.file exactly as classify_cad() does (same tags) and triangulates every face
/// coarsely (Gmsh's 2-D mesher, triangles, size about the model size / 40); sweep_cad() does not
/// use it. \throw as classify_cad() for the file; NoValidResultError when Gmsh cannot mesh the faces
CadPreview preview_cad(const CadSweepSpec& spec);

/// Reads the file and classifies its volumes.
/// \throw IoError for a file that does not exist or cannot be read; InvalidInputError for an
///   unknown extension, a file the kernel cannot read, a model without volumes, a choice naming a
///   missing volume or face, or layer counts that cannot agree (naming the volumes and the curve)
CadClassification classify_cad(const CadSweepSpec& spec);

/// Reads, classifies and sweeps every volume.
/// \throw as classify_cad(); InvalidInputError naming the volume and the reason when a volume is not
///   sweepable; NoValidResultError naming the volume, face or hex when meshing, the projection or
///   the layers fail
CadSweepResult sweep_cad(const CadSweepSpec& spec);

}  // namespace rigidsweep
