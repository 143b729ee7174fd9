#include <fmt/format.h>
#include <gmsh.h>

#include <cmath>
#include <exception>
#include <mutex>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <rigidsweep/sweep/outline_mesher.hpp>
#include <unordered_map>

#include "gmsh_session.hpp"

namespace rigidsweep {
namespace {

using gmsh_detail::GmshSession;

PolyMesh2 run_gmsh(const std::vector<Loop2>& loops, double size) {
  GmshSession session;
  gmsh::model::add("rigidsweep_outline");
  std::vector<int> wires;
  for (const Loop2& loop : loops) {
    std::vector<int> pts, lines;
    for (const Vec2& p : loop) pts.push_back(gmsh::model::geo::addPoint(p.x(), p.y(), 0.0, 2.0 * size));
    for (std::size_t i = 0; i < pts.size(); ++i)
      lines.push_back(gmsh::model::geo::addLine(pts[i], pts[(i + 1) % pts.size()]));
    wires.push_back(gmsh::model::geo::addCurveLoop(lines));
  }
  const int surface = gmsh::model::geo::addPlaneSurface(wires);
  gmsh::model::geo::synchronize();
  gmsh::option::setNumber("Mesh.Algorithm", 6);
  gmsh::option::setNumber("Mesh.RecombineAll", 1);
  gmsh::option::setNumber("Mesh.RecombinationAlgorithm", 1);
  gmsh::option::setNumber("Mesh.SubdivisionAlgorithm", 1);
  gmsh::option::setNumber("Mesh.MeshSizeMax", 2.0 * size);
  {
    gmsh_detail::CapturedStdout quiet;  // Blossom prints warnings
    gmsh::model::mesh::generate(2);
  }

  std::vector<std::size_t> node_tags;
  std::vector<double> coord, param;
  gmsh::model::mesh::getNodes(node_tags, coord, param, -1, -1, false, false);
  PolyMesh2 m;
  std::unordered_map<std::size_t, Index> index;
  for (std::size_t i = 0; i < node_tags.size(); ++i) {
    index[node_tags[i]] = static_cast<Index>(m.points.size());
    m.points.emplace_back(coord[3 * i], coord[3 * i + 1]);
  }
  std::vector<std::size_t> tri_tags, tri_nodes;
  gmsh::model::mesh::getElementsByType(2, tri_tags, tri_nodes, surface);
  if (!tri_tags.empty())
    throw NoValidResultError(
        fmt::format("outline meshing (Gmsh) left {} triangles; the sweep needs quads only", tri_tags.size()));
  std::vector<std::size_t> quad_tags, quad_nodes;
  gmsh::model::mesh::getElementsByType(3, quad_tags, quad_nodes, surface);
  if (quad_tags.empty()) throw NoValidResultError("outline meshing (Gmsh) produced no quads");
  for (std::size_t e = 0; e < quad_tags.size(); ++e) {
    Face f;
    for (int k = 0; k < 4; ++k) f[k] = index.at(quad_nodes[4 * e + static_cast<std::size_t>(k)]);
    m.faces.push_back(f);
  }
  // Nodes no quad uses (geometry points that were merged away) would fail validation.
  std::vector<Index> remap(m.points.size(), -1);
  PolyMesh2 out;
  for (Face& f : m.faces)
    for (int k = 0; k < 4; ++k) {
      Index& r = remap[static_cast<std::size_t>(f[k])];
      if (r < 0) {
        r = static_cast<Index>(out.points.size());
        out.points.push_back(m.points[static_cast<std::size_t>(f[k])]);
      }
      f[k] = r;
    }
  out.faces = std::move(m.faces);
  return out;
}

}  // namespace

PolyMesh2 mesh_outline_quads(const std::vector<Loop2>& loops, double size) {
  validate_outline(loops, "source.loops");
  if (!(size > 0.0) || !std::isfinite(size))
    throw InvalidInputError(fmt::format("source.size must be a positive element size (got {})", size));
  const double diag = bbox_diagonal(loops[0]);
  if (diag / size > 1e4)
    throw InvalidInputError(fmt::format(
        "source.size {} is tiny for an outline of diagonal {} (more than 10^8 elements); use a larger size",
        size, diag));
  std::lock_guard<std::mutex> lock(gmsh_detail::gmsh_mutex());
  PolyMesh2 m;
  try {
    m = run_gmsh(oriented_outline(loops), size);
  } catch (const Error&) {
    throw;
  } catch (const std::string& e) {
    throw NoValidResultError("outline meshing (Gmsh) failed: " + e);
  } catch (const std::exception& e) {
    throw NoValidResultError(std::string("outline meshing (Gmsh) failed: ") + e.what());
  } catch (...) {
    throw NoValidResultError("outline meshing (Gmsh) failed with an unknown error");
  }
  validate_mesh(m);
  return m;
}

}  // namespace rigidsweep
