// Reading a CAD file through Gmsh's OpenCASCADE kernel into CadTopology (docs/CAD_SWEEP.md,
// "Reading the geometry").
#include "cad_model.hpp"

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/step_structure.hpp>
#include <set>
#include <vector>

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

namespace {

void import_shapes(const CadSweepSpec& spec, GmshClock& clock, bool labels) {
  gmsh::model::add("rigidsweep_cad");
  gmsh::vectorpair shapes;
  CapturedStdout captured;
  try {
    clock.time([&] {
      gmsh::option::setNumber("Geometry.OCCImportLabels", labels ? 1 : 0);
      gmsh::model::occ::importShapes(spec.file, shapes, /*highestDimOnly=*/true);
      gmsh::model::occ::synchronize();
    });
  } catch (const std::string& e) {
    const std::string said = captured.error_line();
    throw InvalidInputError(fmt::format("{}: the CAD kernel cannot read it: {}{}", spec.file, e,
                                        said.empty() ? "" : " (" + said + ")"));
  }
}

Vec3 point_of(int tag) {
  std::vector<double> x;
  gmsh::model::getValue(0, tag, {}, x);
  return Vec3(x[0], x[1], x[2]);
}

}  // namespace

std::optional<std::map<int, std::string>> names_by_structure(const StepStructure& structure,
                                                             const std::vector<std::pair<int, int>>& volumes,
                                                             std::string& why) {
  const std::vector<StepSolid>& solids = structure.solids;
  if (solids.size() != volumes.size()) {
    why = fmt::format("the file's product structure has {} solids, Gmsh read {} volumes", solids.size(),
                      volumes.size());
    return std::nullopt;
  }
  double xmin, ymin, zmin, xmax, ymax, zmax;
  gmsh::model::getBoundingBox(-1, -1, xmin, ymin, zmin, xmax, ymax, zmax);
  const double size = std::sqrt((xmax - xmin) * (xmax - xmin) + (ymax - ymin) * (ymax - ymin) +
                                (zmax - zmin) * (zmax - zmin));
  const double tol = std::max(1e-7 * size, 1e-12);
  // Gmsh's labels name a volume by the labelled shape whose bounding box it has: two volumes with
  // one box would be named by Gmsh's search order, which this does not reproduce.
  {
    const double box_tol = 1e-5 * size;
    std::vector<std::array<double, 6>> boxes(volumes.size());
    std::vector<std::size_t> order(volumes.size());
    for (std::size_t i = 0; i < volumes.size(); ++i) {
      auto& b = boxes[i];
      gmsh::model::getBoundingBox(3, volumes[i].second, b[0], b[1], b[2], b[3], b[4], b[5]);
      order[i] = i;
    }
    auto sum = [&](std::size_t i) {
      double t = 0.0;
      for (double v : boxes[i]) t += v;
      return t;
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return sum(a) < sum(b); });
    for (std::size_t a = 0; a < order.size(); ++a)
      for (std::size_t b = a + 1; b < order.size() && sum(order[b]) - sum(order[a]) <= 6 * box_tol; ++b) {
        bool same = true;
        for (int k = 0; k < 6 && same; ++k)
          same = std::abs(boxes[order[a]][k] - boxes[order[b]][k]) <= box_tol;
        if (same) {
          why = fmt::format("volumes {} and {} have the same bounding box", volumes[order[a]].second,
                            volumes[order[b]].second);
          return std::nullopt;
        }
      }
  }
  auto centroid = [](const std::vector<Vec3>& p) {
    Vec3 c = Vec3::Zero();
    for (const Vec3& x : p) c += x;
    return Vec3(c / static_cast<double>(p.size()));
  };
  std::vector<Vec3> solid_centre(solids.size());
  std::vector<std::size_t> by_x(solids.size());
  for (std::size_t i = 0; i < solids.size(); ++i) {
    if (solids[i].vertices.empty()) {
      why = fmt::format("solid #{} has no vertices", solids[i].entity);
      return std::nullopt;
    }
    solid_centre[i] = centroid(solids[i].vertices);
    by_x[i] = i;
  }
  std::sort(by_x.begin(), by_x.end(),
            [&](std::size_t a, std::size_t b) { return solid_centre[a][0] < solid_centre[b][0]; });
  // Every vertex of the solid within tol of exactly one of the volume's, one to one.
  auto same_vertices = [&](const std::vector<Vec3>& mine, std::vector<Vec3> theirs) {
    if (mine.size() != theirs.size()) return false;
    std::sort(theirs.begin(), theirs.end(), [](const Vec3& a, const Vec3& b) { return a[0] < b[0]; });
    std::vector<bool> taken(theirs.size(), false);
    for (const Vec3& p : mine) {
      auto lo = std::lower_bound(theirs.begin(), theirs.end(), p[0] - tol,
                                 [](const Vec3& a, double x) { return a[0] < x; });
      std::size_t hit = theirs.size(), hits = 0;
      for (auto it = lo; it != theirs.end() && (*it)[0] <= p[0] + tol; ++it)
        if ((*it - p).lpNorm<Eigen::Infinity>() <= tol) {
          hit = static_cast<std::size_t>(it - theirs.begin());
          ++hits;
        }
      if (hits != 1 || taken[hit]) return false;
      taken[hit] = true;
    }
    return true;
  };
  std::map<int, std::string> names;
  std::vector<int> volume_of(solids.size(), 0);
  for (const auto& [dim, v] : volumes) {
    gmsh::vectorpair pts, faces;
    gmsh::model::getBoundary({{3, v}}, pts, false, false, true);
    gmsh::model::getBoundary({{3, v}}, faces, false, false, false);
    std::set<int> point_tags, face_tags;
    for (const auto& [d, t] : pts)
      if (d == 0) point_tags.insert(std::abs(t));
    for (const auto& [d, t] : faces) face_tags.insert(std::abs(t));
    std::vector<Vec3> xs;
    xs.reserve(point_tags.size());
    for (int t : point_tags) xs.push_back(point_of(t));
    if (xs.empty()) {
      why = fmt::format("volume {} has no points", v);
      return std::nullopt;
    }
    const Vec3 c = centroid(xs);
    auto lo = std::lower_bound(by_x.begin(), by_x.end(), c[0] - tol,
                               [&](std::size_t i, double x) { return solid_centre[i][0] < x; });
    std::size_t found = solids.size(), count = 0;
    for (auto it = lo; it != by_x.end() && solid_centre[*it][0] <= c[0] + tol; ++it) {
      const StepSolid& s = solids[*it];
      if ((solid_centre[*it] - c).lpNorm<Eigen::Infinity>() > tol || s.faces != face_tags.size()) continue;
      if (!same_vertices(s.vertices, xs)) continue;
      found = *it;
      ++count;
    }
    if (count != 1) {
      why = count == 0 ? fmt::format("volume {} matches no solid of the file", v)
                       : fmt::format("volume {} matches {} solids of the file", v, count);
      return std::nullopt;
    }
    if (volume_of[found] != 0) {
      why = fmt::format("volumes {} and {} both match solid #{}", volume_of[found], v, solids[found].entity);
      return std::nullopt;
    }
    volume_of[found] = v;
    names[v] = solids[found].name;
  }
  return names;
}

std::string names_note(const ImportNotes& notes) {
  switch (notes.names) {
    case ImportNotes::Names::product_structure:
      return "volume names: from the STEP file's product structure";
    case ImportNotes::Names::labels:
      return notes.why_labels.empty()
                 ? std::string("volume names: from Gmsh's labels")
                 : fmt::format("volume names: from Gmsh's labels, not the product structure: {}",
                               notes.why_labels);
    case ImportNotes::Names::none:
      break;
  }
  return "volume names: not read (names off): every volume is volume_<tag>";
}

ImportNotes import_model(const CadSweepSpec& spec, GmshClock& clock, NamesRead how) {
  const fs::path path(spec.file);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("cannot open '{}': no such file", spec.file));
  if (fs::is_directory(path, ec)) throw IoError(fmt::format("cannot read '{}': it is a folder", spec.file));
  const std::string ext = lower_extension(path);
  if (ext != ".step" && ext != ".stp" && ext != ".iges" && ext != ".igs" && ext != ".brep")
    throw InvalidInputError(fmt::format(
        "{}: unknown CAD file type '{}': the CAD sweep reads .step .stp .iges .igs .brep", spec.file, ext));
  ImportNotes notes;
  // A STEP file's names come from its product structure, read by the project (linear), with
  // Gmsh's labels off: Gmsh 4.8 reads labels in time that grows as the square of the solids.
  std::optional<StepStructure> structure;
  const bool step = ext == ".step" || ext == ".stp";
  if (spec.read_names && step && how == NamesRead::automatic) {
    try {
      structure = read_step_structure(spec.file);
      if (!structure->unsupported.empty()) {
        notes.why_labels = structure->unsupported;
        structure.reset();
      }
    } catch (const InvalidInputError& e) {
      notes.why_labels = e.what();  // Gmsh decides whether the file can be read at all
    } catch (const IoError& e) {
      notes.why_labels = e.what();
    }
  }
  import_shapes(spec, clock, spec.read_names && !structure);
  gmsh::vectorpair volumes;
  gmsh::model::getEntities(volumes, 3);
  if (spec.read_names) notes.names = ImportNotes::Names::labels;
  if (structure) {
    std::string why;
    std::optional<std::map<int, std::string>> found;
    clock.time([&] { found = names_by_structure(*structure, volumes, why); });
    if (found) {
      for (const auto& [v, n] : *found)
        if (!n.empty()) gmsh::model::setEntityName(3, v, n);
      notes.names = ImportNotes::Names::product_structure;
    } else {
      // Not certain: the labelled read, slow but Gmsh's own names.
      notes.why_labels = why;
      gmsh::model::remove();
      import_shapes(spec, clock, true);
      gmsh::model::getEntities(volumes, 3);
    }
  }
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
  if (volumes.size() < 2) return notes;
  // A STEP assembly keeps each solid's own faces: fragment makes touching volumes share them. Only
  // volumes whose boxes touch can share anything, so each cluster is fragmented on its own (one
  // fragment of everything grew faster than the volume count; docs/CAD_SWEEP.md, "Reading the
  // geometry"). The names survive through each fragment's map from input to output volumes.
  double xmin, ymin, zmin, xmax, ymax, zmax;
  gmsh::model::getBoundingBox(-1, -1, xmin, ymin, zmin, xmax, ymax, zmax);
  const double size = std::sqrt((xmax - xmin) * (xmax - xmin) + (ymax - ymin) * (ymax - ymin) +
                                (zmax - zmin) * (zmax - zmin));
  std::vector<Box3> boxes(volumes.size());
  for (std::size_t i = 0; i < volumes.size(); ++i) {
    Box3& b = boxes[i];
    gmsh::model::getBoundingBox(3, volumes[i].second, b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]);
  }
  // 10x the topology's tolerance (read_topology): OCC's boxes enclose the shape with its tolerance,
  // so a larger margin only joins more clusters, which costs time, never correctness.
  const std::vector<std::vector<std::size_t>> clusters = touching_clusters(boxes, 1e-5 * size);
  std::map<int, std::string> names;  // output volume -> name
  try {
    for (const std::vector<std::size_t>& cluster : clusters) {
      if (cluster.size() < 2) continue;
      gmsh::vectorpair object{volumes[cluster.front()]}, tool, out;
      for (std::size_t k = 1; k < cluster.size(); ++k) tool.push_back(volumes[cluster[k]]);
      std::map<int, std::string> name_of;
      for (std::size_t i : cluster) {
        std::string n;
        gmsh::model::getEntityName(3, volumes[i].second, n);
        name_of[volumes[i].second] = n;
      }
      std::vector<gmsh::vectorpair> map;
      clock.time([&] { gmsh::model::occ::fragment(object, tool, out, map); });
      std::map<int, std::pair<std::size_t, std::string>> best;  // output volume -> (pieces, name)
      for (std::size_t k = 0; k < cluster.size() && k < map.size(); ++k) {
        const std::string& n = name_of[volumes[cluster[k]].second];
        for (const auto& [d, v] : map[k]) {
          if (d != 3) continue;
          auto it = best.find(v);
          if (it == best.end() || map[k].size() < it->second.first) best[v] = {map[k].size(), n};
        }
      }
      for (const auto& [v, p] : best) names[v] = p.second;
    }
    clock.time([&] { gmsh::model::occ::synchronize(); });
  } catch (const std::string& e) {
    throw InvalidInputError(
        fmt::format("{}: making the volumes conformal (fragment) failed: {}", spec.file, e));
  }
  for (const auto& [v, n] : names)
    if (!n.empty()) gmsh::model::setEntityName(3, v, n);
  return notes;
}

std::vector<std::vector<std::size_t>> touching_clusters(const std::vector<Box3>& boxes, double tol) {
  // Sweep and prune along x, then union-find: near linear when few boxes overlap in x at once.
  const std::size_t n = boxes.size();
  std::vector<std::size_t> order(n), parent(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = parent[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return boxes[a].lo[0] != boxes[b].lo[0] ? boxes[a].lo[0] < boxes[b].lo[0] : a < b;
  });
  auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::vector<std::size_t> active;
  for (std::size_t i : order) {
    const Box3& b = boxes[i];
    std::erase_if(active, [&](std::size_t j) { return boxes[j].hi[0] < b.lo[0] - tol; });
    for (std::size_t j : active) {
      const Box3& c = boxes[j];
      bool touch = true;
      for (int k = 0; k < 3 && touch; ++k) touch = c.lo[k] <= b.hi[k] + tol && b.lo[k] <= c.hi[k] + tol;
      if (touch) {
        const std::size_t ri = find(i), rj = find(j);
        parent[std::max(ri, rj)] = std::min(ri, rj);
      }
    }
    active.push_back(i);
  }
  // Clusters in the order of their first box, each in the boxes' order (what the fragment is given).
  std::vector<std::vector<std::size_t>> out;
  std::vector<std::size_t> slot(n, n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = find(i);
    if (slot[r] == n) {
      slot[r] = out.size();
      out.emplace_back();
    }
    out[slot[r]].push_back(i);
  }
  return out;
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
