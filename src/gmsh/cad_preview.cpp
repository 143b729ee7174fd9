// A coarse triangulation of every face of a CAD model, for `rigidsweep serve` to show the faces
// coloured by their role before anything is swept (sweep/cad_sweep.hpp, preview_cad). Separate
// from the sweep: it imports the file the same way (cad_model.hpp), so the face tags agree with
// classify_cad()'s, and only asks Gmsh for triangles.
#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>

#include "cad_model.hpp"
#include "gmsh_session.hpp"

namespace rigidsweep {

CadPreview preview_cad(const CadSweepSpec& spec) {
  check_cad_spec(spec);
  const std::lock_guard<std::mutex> lock(gmsh_detail::gmsh_mutex());
  gmsh_detail::GmshSession session;
  try {
    gmsh_detail::GmshClock clock;
    gmsh_detail::import_model(spec, clock);
    const CadTopology topo = gmsh_detail::read_topology(spec.file, clock);
    CadPreview out;
    double x0, y0, z0, x1, y1, z1;
    gmsh::model::getBoundingBox(-1, -1, x0, y0, z0, x1, y1, z1);
    out.bbox_min = Vec3(x0, y0, z0);
    out.bbox_max = Vec3(x1, y1, z1);
    out.size = topo.model_size / 40.0;
    gmsh::option::setNumber("Mesh.Algorithm", 6);
    gmsh::option::setNumber("Mesh.RecombineAll", 0);
    gmsh::option::setNumber("Mesh.SubdivisionAlgorithm", 0);
    gmsh::option::setNumber("Mesh.MeshSizeMax", out.size);
    gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
    try {
      gmsh::model::mesh::generate(2);
    } catch (const std::string& e) {
      throw NoValidResultError(
          fmt::format("{}: triangulating the faces for display (Gmsh) failed: {}", spec.file, e));
    }
    for (const auto& [tag, face] : topo.faces) {
      CadFaceTriangulation t;
      t.face = tag;
      std::vector<std::size_t> nodes;
      std::vector<double> coord, param;
      gmsh::model::mesh::getNodes(nodes, coord, param, 2, tag, /*includeBoundary=*/true, false);
      std::map<std::size_t, Index> local;
      for (std::size_t k = 0; k < nodes.size(); ++k)
        if (local.emplace(nodes[k], static_cast<Index>(t.points.size())).second)
          t.points.emplace_back(coord[3 * k], coord[3 * k + 1], coord[3 * k + 2]);
      std::vector<int> types;
      std::vector<std::vector<std::size_t>> elements, element_nodes;
      gmsh::model::mesh::getElements(types, elements, element_nodes, 2, tag);
      for (std::size_t i = 0; i < types.size(); ++i) {
        if (types[i] != 2) continue;  // 3-node triangles only (no recombination was asked)
        const std::vector<std::size_t>& en = element_nodes[i];
        for (std::size_t k = 0; k + 2 < en.size(); k += 3) {
          std::array<Index, 3> tri{};
          bool ok = true;
          for (std::size_t j = 0; j < 3; ++j) {
            const auto it = local.find(en[k + j]);
            if (it == local.end()) {
              ok = false;
              break;
            }
            tri[j] = it->second;
          }
          if (ok) t.triangles.push_back(tri);
        }
      }
      out.faces.push_back(std::move(t));
    }
    return out;
  } catch (const Error&) {
    throw;
  } catch (const std::string& e) {
    throw NoValidResultError(fmt::format("{}: the CAD kernel (Gmsh) failed: {}", spec.file, e));
  }
}

}  // namespace rigidsweep
