// Reading a CAD file through Gmsh's OpenCASCADE kernel into CadTopology (docs/CAD_SWEEP.md,
// "Reading the geometry").
#include "cad_model.hpp"

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <rigidsweep/error.hpp>
#include <set>

#include "gmsh_session.hpp"

namespace rigidsweep::gmsh_detail {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

std::string leaf_name(const std::string& label) {
  // Gmsh reports STEP labels as paths ("Shapes/.../rod"); OCC's own placeholders name nothing.
  std::string s =
      label.substr(label.find_last_of('/') == std::string::npos ? 0 : label.find_last_of('/') + 1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  if (s.find("Open CASCADE") != std::string::npos || s.find("OpenCASCADE") != std::string::npos) return {};
  return s;
}

Vec3 GmshClock::curve_point(int c, double t) {
  std::vector<double> x;
  time([&] { gmsh::model::getValue(1, c, {t}, x); });
  return Vec3(x[0], x[1], x[2]);
}

void import_model(const CadSweepSpec& spec, GmshClock& clock) {
  const fs::path path(spec.file);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("cannot open '{}': no such file", spec.file));
  if (fs::is_directory(path, ec)) throw IoError(fmt::format("cannot read '{}': it is a folder", spec.file));
  const std::string ext = lower_extension(path);
  if (ext != ".step" && ext != ".stp" && ext != ".iges" && ext != ".igs" && ext != ".brep")
    throw InvalidInputError(fmt::format(
        "{}: unknown CAD file type '{}': the CAD sweep reads .step .stp .iges .igs .brep", spec.file, ext));
  gmsh::model::add("rigidsweep_cad");
  gmsh::vectorpair shapes;
  {
    CapturedStdout captured;
    try {
      clock.time([&] {
        gmsh::model::occ::importShapes(spec.file, shapes, /*highestDimOnly=*/true);
        gmsh::model::occ::synchronize();
      });
    } catch (const std::string& e) {
      const std::string said = captured.error_line();
      throw InvalidInputError(fmt::format("{}: the CAD kernel cannot read it: {}{}", spec.file, e,
                                          said.empty() ? "" : " (" + said + ")"));
    }
  }
  gmsh::vectorpair volumes;
  gmsh::model::getEntities(volumes, 3);
  if (volumes.empty()) {
    gmsh::vectorpair any;
    gmsh::model::getEntities(any);
    throw InvalidInputError(
        any.empty()
            ? fmt::format("{}: no shape could be read (an empty or corrupt {} file)", spec.file, ext)
            : fmt::format("{}: the model has no solid ({} points, curves or surfaces, no volume); the "
                          "CAD sweep meshes volumes",
                          spec.file, any.size()));
  }
  if (volumes.size() < 2) return;
  // A STEP assembly keeps each solid's own faces: fragment makes touching volumes share them.
  // The names survive through the fragment's map from input to output volumes.
  std::map<int, std::string> name_of;
  for (const auto& [d, v] : volumes) {
    std::string n;
    gmsh::model::getEntityName(3, v, n);
    name_of[v] = n;
  }
  gmsh::vectorpair object{volumes.front()}, tool(volumes.begin() + 1, volumes.end()), out;
  std::vector<gmsh::vectorpair> map;
  try {
    clock.time([&] {
      gmsh::model::occ::fragment(object, tool, out, map);
      gmsh::model::occ::synchronize();
    });
  } catch (const std::string& e) {
    throw InvalidInputError(
        fmt::format("{}: making the volumes conformal (fragment) failed: {}", spec.file, e));
  }
  std::map<int, std::pair<std::size_t, std::string>> best;  // output volume -> (pieces, name)
  for (std::size_t i = 0; i < volumes.size() && i < map.size(); ++i) {
    const std::string& n = name_of[volumes[i].second];
    for (const auto& [d, v] : map[i]) {
      if (d != 3) continue;
      auto it = best.find(v);
      if (it == best.end() || map[i].size() < it->second.first) best[v] = {map[i].size(), n};
    }
  }
  for (const auto& [v, p] : best)
    if (!p.second.empty()) gmsh::model::setEntityName(3, v, p.second);
}

CadTopology read_topology(const std::string& file, GmshClock& clock) {
  CadTopology topo;
  topo.file = file;
  double xmin, ymin, zmin, xmax, ymax, zmax;
  gmsh::model::getBoundingBox(-1, -1, xmin, ymin, zmin, xmax, ymax, zmax);
  topo.model_size = std::sqrt((xmax - xmin) * (xmax - xmin) + (ymax - ymin) * (ymax - ymin) +
                              (zmax - zmin) * (zmax - zmin));
  const double tol = 1e-6 * topo.model_size;
  gmsh::vectorpair volumes;
  gmsh::model::getEntities(volumes, 3);
  std::set<std::string> used;
  for (const auto& [d, v] : volumes) {
    CadVolume vol;
    vol.tag = v;
    std::string label;
    gmsh::model::getEntityName(3, v, label);
    vol.name = leaf_name(label);
    if (vol.name.empty() || used.count(vol.name)) vol.name = fmt::format("volume_{}", v);
    used.insert(vol.name);
    gmsh::vectorpair faces;
    clock.time([&] { gmsh::model::getBoundary({{3, v}}, faces, false, false, false); });
    std::set<int> seen;
    for (const auto& [fd, f] : faces)
      if (seen.insert(std::abs(f)).second) vol.faces.push_back(std::abs(f));
    topo.volumes.push_back(std::move(vol));
  }
  for (const CadVolume& vol : topo.volumes)
    for (int f : vol.faces) {
      if (topo.faces.count(f)) continue;
      CadFace face;
      face.tag = f;
      std::string label;
      gmsh::model::getEntityName(2, f, label);
      face.name = leaf_name(label);
      if (face.name.empty()) face.name = fmt::format("surface_{}", f);
      gmsh::model::getType(2, f, face.type);
      clock.time([&] { gmsh::model::occ::getMass(2, f, face.area); });
      gmsh::vectorpair curves;
      clock.time([&] { gmsh::model::getBoundary({{2, f}}, curves, false, true, false); });
      // The curves come chained, loops one after the other: cut where a loop closes.
      struct Piece {
        CadLoopCurve c;
        Vec3 a, b;
      };
      std::vector<Piece> pieces;
      for (const auto& [cd, sc] : curves) {
        const int c = std::abs(sc);
        if (!topo.curves.count(c)) {
          CadCurve cc;
          cc.tag = c;
          gmsh::model::getType(1, c, cc.type);
          clock.time([&] { gmsh::model::occ::getMass(1, c, cc.length); });
          std::vector<double> lo, hi;
          gmsh::model::getParametrizationBounds(1, c, lo, hi);
          const Vec3 p0 = clock.curve_point(c, lo[0]), p1 = clock.curve_point(c, hi[0]);
          std::vector<int> up, down;
          gmsh::model::getAdjacencies(1, c, up, down);
          for (int vtx : down) {
            std::vector<double> x;
            gmsh::model::getValue(0, vtx, {}, x);
            const Vec3 q(x[0], x[1], x[2]);
            if ((q - p0).norm() <= tol && cc.start_vertex == 0)
              cc.start_vertex = vtx;
            else if ((q - p1).norm() <= tol)
              cc.end_vertex = vtx;
          }
          if (cc.end_vertex == 0) cc.end_vertex = cc.start_vertex;  // a closed curve
          topo.curves[c] = cc;
        }
        if (topo.curves[c].length <= 1e-9 * topo.model_size) continue;  // a pole, a collapsed edge
        std::vector<double> lo, hi;
        gmsh::model::getParametrizationBounds(1, c, lo, hi);
        Vec3 a = clock.curve_point(c, lo[0]), b = clock.curve_point(c, hi[0]);
        if (sc < 0) std::swap(a, b);
        pieces.push_back({CadLoopCurve{c, sc < 0}, a, b});
      }
      std::vector<bool> taken(pieces.size(), false);
      for (std::size_t k = 0; k < pieces.size(); ++k) {
        if (taken[k]) continue;
        CadLoop loop{pieces[k].c};
        taken[k] = true;
        const Vec3 start = pieces[k].a;
        Vec3 end = pieces[k].b;
        // Gmsh gives the curves chained: follow its order while it goes on from the end, so that
        // a closed curve (a circle, which ends where it starts) does not close the loop early.
        std::size_t at = k;
        while (true) {
          std::size_t next = pieces.size();
          if (at + 1 < pieces.size() && !taken[at + 1] && (pieces[at + 1].a - end).norm() <= tol)
            next = at + 1;
          else if ((end - start).norm() <= tol)
            break;
          for (std::size_t j = 0; j < pieces.size() && next == pieces.size(); ++j)
            if (!taken[j] && (pieces[j].a - end).norm() <= tol) next = j;
          if (next == pieces.size()) break;  // an open chain; the classification will say so
          taken[next] = true;
          loop.push_back(pieces[next].c);
          end = pieces[next].b;
          at = next;
        }
        face.loops.push_back(std::move(loop));
      }
      topo.faces[f] = std::move(face);
    }
  return topo;
}

}  // namespace rigidsweep::gmsh_detail
