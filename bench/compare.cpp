// Every deformation method on the same generated cases (docs/BASELINES.md, docs/BENCHMARKS.md
// "Method comparison"): 2-D handle deformations with each Deformer method, and sweeps with each
// projection method. Prints Markdown tables; measures, never asserts.
//   bench_compare [--markdown FILE] [--examples DIR]
#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <string>
#include <vector>

#include "util/index.hpp"
#include "util/stopwatch.hpp"

using namespace rigidsweep;
namespace fs = std::filesystem;

namespace {

using util::now_seconds;
using util::sz;

Vec2 rotate(const Vec2& p, double deg, const Vec2& c) {
  const double a = deg * std::numbers::pi / 180.0;
  const Vec2 d = p - c;
  return c + Vec2(std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y());
}

// ---- 2-D cases ------------------------------------------------------------------------------

struct DeformCase {
  std::string name;
  PolyMesh2 mesh;
  std::vector<Handle> handles;
};

PolyMesh2 bar(Index nx, Index ny, bool triangles) {
  PolyMesh2 q = make_grid(nx, ny, Vec2(0, 0), Vec2(4, 1));
  PolyMesh2 m = triangles ? split_quads(q, DiagonalRule::alternate) : q;
  validate_mesh(m);
  return m;
}

/// Left end fixed, right end placed rigidly at the end of the isometric arc of the centre line.
std::vector<Handle> bend(const PolyMesh2& m, double deg) {
  const double theta = deg * std::numbers::pi / 180.0, r = 4.0 / theta;
  const Vec2 c(0.0, 0.5 + r), end = c + r * Vec2(std::sin(theta), -std::cos(theta));
  std::vector<Handle> h;
  for (Index v = 0; v < m.n_vertices(); ++v) {
    const Vec2& p = m.points[sz(v)];
    if (p.x() < 1e-12) h.push_back({v, p});
    if (p.x() > 4 - 1e-12) h.push_back({v, rotate(p, deg, Vec2(4, 0.5)) + (end - Vec2(4, 0.5))});
  }
  return h;
}

std::vector<DeformCase> deform_cases(const fs::path& examples) {
  std::vector<DeformCase> cases;
  {
    PolyMesh2 m = bar(160, 40, true);
    auto h = bend(m, 90);
    cases.push_back({"bar bend 90° (tri)", m, std::move(h)});
    auto h2 = bend(m, 180);
    cases.push_back({"bar bend 180° (tri)", std::move(m), std::move(h2)});
  }
  {
    PolyMesh2 m = bar(120, 30, false);
    auto h = bend(m, 90);
    cases.push_back({"bar bend 90° (quad)", std::move(m), std::move(h)});
  }
  {
    // Large handle rotation: the rim of an O-grid disk fixed, its centre turned by 120°.
    OGridOptions g;
    g.n_core = 24;
    g.n_radial = 24;
    PolyMesh2 m = make_ogrid_disk(g);
    std::vector<Handle> h;
    for (Index v = 0; v < m.n_vertices(); ++v) {
      const Vec2& p = m.points[sz(v)];
      if (p.norm() > 1 - 1e-9) h.push_back({v, p});
      if (p.norm() < 0.2) h.push_back({v, rotate(p, 120, Vec2::Zero())});
    }
    cases.push_back({"disk centre turned 120° (quad)", std::move(m), std::move(h)});
  }
  {
    const fs::path mesh = examples / "figure.msh", handles = examples / "figure_wave.json";
    PolyMesh2 m = read_poly_mesh(mesh);
    validate_mesh(m);
    auto h = read_handle_file(handles, m).handles;
    cases.push_back({"figure with limbs (tri, figure_wave.json)", std::move(m), std::move(h)});
  }
  return cases;
}

/// min over rotations R of ‖J − R‖²_F for a 2×2 J (closed form: the best rotation maximises tr RᵀJ).
double arap_defect(const Eigen::Matrix2d& J) {
  const double a = J(0, 0) + J(1, 1), b = J(1, 0) - J(0, 1);
  return J.squaredNorm() - 2.0 * std::hypot(a, b) + 2.0;
}

double triangle_defect(const Vec2& s0, const Vec2& s1, const Vec2& s2, const Vec2& z0, const Vec2& z1,
                       const Vec2& z2) {
  Eigen::Matrix2d S, Z;
  S << s1 - s0, s2 - s0;
  Z << z1 - z0, z2 - z0;
  return arap_defect(Z * S.inverse());
}

/// Rest-area-weighted mean of min_R ‖J − R‖²_F (docs/BASELINES.md); a quad counts as the mean of
/// its four corner triangles.
double arap_distortion(const PolyMesh2& m, std::span<const Vec2> x) {
  double sum = 0.0, area = 0.0;
  for (const Face& f : m.faces) {
    const double a = signed_area(f, m.points);
    double d = 0.0;
    for (int k = 0; k < f.size(); ++k) {
      const Index v = f[k], n = f.next(k), p = f.prev(k);
      d += triangle_defect(m.points[sz(v)], m.points[sz(n)], m.points[sz(p)], x[sz(v)], x[sz(n)], x[sz(p)]);
      if (f.size() == 3) break;
    }
    sum += a * d / (f.size() == 3 ? 1.0 : 4.0);
    area += a;
  }
  return sum / area;
}

struct Row {
  std::vector<std::string> cells;
};

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "—";
  return fmt::format("{:.{}f}", v, digits);
}

std::string markdown_table(const std::vector<std::string>& head, const std::vector<Row>& rows) {
  std::string s = "|";
  for (const auto& h : head) s += " " + h + " |";
  s += "\n|";
  for (std::size_t i = 0; i < head.size(); ++i) s += i < 2 ? "---|" : "---:|";
  s += "\n";
  for (const Row& r : rows) {
    s += "|";
    for (const auto& c : r.cells) s += " " + c + " |";
    s += "\n";
  }
  return s;
}

std::vector<Row> run_deform_cases(const std::vector<DeformCase>& cases, std::string& sizes) {
  const Method methods[] = {Method::paper,    Method::siiv,   Method::arap,
                            Method::igarashi, Method::affine, Method::laplace};
  std::vector<Row> rows;
  for (const DeformCase& c : cases) {
    sizes += fmt::format("- {}: {} vertices, {} elements, {} handles\n", c.name, c.mesh.n_vertices(),
                         c.mesh.n_faces(), c.handles.size());
    for (Method m : methods) {
      DeformOptions o;
      o.method = m;
      const double t0 = now_seconds();
      Row row;
      try {
        // The faster of two runs: the first one also pays for cold caches on a shared machine.
        double t = std::numeric_limits<double>::infinity();
        DeformResult r;
        for (int run = 0; run < 2; ++run) {
          const double t1 = now_seconds();
          r = deform(c.mesh, c.handles, o);
          t = std::min(t, now_seconds() - t1);
        }
        double min_angle = std::numeric_limits<double>::infinity(), min_sj = min_angle, mean_sj = 0.0;
        for (const Face& f : c.mesh.faces) {
          min_angle = std::min(min_angle, min_angle_deg(f, r.positions));
          const double sj = planar_scaled_jacobian(f, r.positions);
          min_sj = std::min(min_sj, sj);
          mean_sj += sj;
        }
        mean_sj /= static_cast<double>(c.mesh.n_faces());
        row.cells = {c.name,
                     std::string(to_string(m)),
                     fmt::format("{}", r.inverted_count),
                     fmt::format("{:.1e}", r.max_handle_error / bbox_diagonal(c.mesh.points)),
                     fixed(min_angle, 1),
                     fixed(min_sj, 3),
                     fixed(mean_sj, 3),
                     fmt::format("{} – {}", fixed(r.area_ratio_min, 3), fixed(r.area_ratio_max, 3)),
                     fixed(arap_distortion(c.mesh, r.positions), 4),
                     fmt::format("{}", r.iterations),
                     fixed(t, 3)};
      } catch (const Error& e) {
        row.cells = {c.name,
                     std::string(to_string(m)),
                     fmt::format("failed: {}", e.what()),
                     "",
                     "",
                     "",
                     "",
                     "",
                     "",
                     "",
                     ""};
      }
      rows.push_back(std::move(row));
      fmt::print(stderr, "  {} / {}: {} s\n", c.name, to_string(m), fixed(now_seconds() - t0, 2));
    }
  }
  return rows;
}

// ---- sweeps ---------------------------------------------------------------------------------

Loop2 square_loop(double h, Vec2 c = Vec2::Zero()) {
  return {c + Vec2(-h, -h), c + Vec2(h, -h), c + Vec2(h, h), c + Vec2(-h, h)};
}

Loop2 circle_loop(int n, double r, Vec2 c) {
  Loop2 l;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    l.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
  }
  return l;
}

/// Five-point star, tips at radius 1, inner corners at ri, first tip at 90°.
Loop2 star_loop(double ri) {
  Loop2 l;
  for (int i = 0; i < 10; ++i) {
    const double a = std::numbers::pi / 2 + std::numbers::pi * i / 5;
    l.push_back((i % 2 == 0 ? 1.0 : ri) * Vec2(std::cos(a), std::sin(a)));
  }
  return l;
}

struct SweepCase {
  std::string name;
  SweepSpec spec;
};

SweepSpec extrude(PolyMesh2 source, std::vector<Loop2> target, Index layers, double twist = 0.0) {
  SweepSpec s;
  s.source.mesh = std::move(source);
  s.target.loops = std::move(target);
  s.path.type = PathType::extrude;
  s.path.length = 2.0;
  s.path.layers = layers;
  s.path.twist_deg = twist;
  return s;
}

std::vector<SweepCase> sweep_cases() {
  OGridOptions g;
  g.n_core = 16;
  g.n_radial = 12;
  const PolyMesh2 disk = make_ogrid_disk(g);
  std::vector<SweepCase> c;
  c.push_back({"circle → square", extrude(disk, {square_loop(1.0)}, 8)});
  c.push_back({"circle → star (inner r 0.7)", extrude(disk, {star_loop(0.7)}, 8)});
  c.push_back({"circle → star (inner r 0.5)", extrude(disk, {star_loop(0.5)}, 8)});
  c.push_back(
      {"ring → square, hole offset", extrude(make_annulus(96, 12, 0.4, 1.0),
                                             {square_loop(1.0), circle_loop(96, 0.24, Vec2(0.3, 0.2))}, 8)});
  c.push_back({"circle → square, twist 180°", extrude(disk, {square_loop(1.0)}, 12, 180.0)});
  return c;
}

std::vector<Row> run_sweep_cases(const std::vector<SweepCase>& cases, std::string& sizes) {
  const ProjectionMethod methods[] = {ProjectionMethod::paper,  ProjectionMethod::siiv,
                                      ProjectionMethod::arap,   ProjectionMethod::igarashi,
                                      ProjectionMethod::affine, ProjectionMethod::laplace};
  std::vector<Row> rows;
  for (const SweepCase& c : cases) {
    sizes += fmt::format("- {}: {} source nodes, {} quads, {} layers\n", c.name,
                         c.spec.source.mesh->n_vertices(), c.spec.source.mesh->n_faces(), c.spec.path.layers);
    for (ProjectionMethod m : methods) {
      SweepSpec spec = c.spec;
      spec.projection = m;
      SweepOptions so;
      so.check_hexes = false;  // counted here, so that a folded result is measured, not refused
      const double t0 = now_seconds();
      Row row;
      try {
        double t = std::numeric_limits<double>::infinity();
        SweepResult r;
        for (int run = 0; run < 2; ++run) {  // the faster of two runs, as above
          const double t1 = now_seconds();
          r = sweep(spec, so);
          t = std::min(t, now_seconds() - t1);
        }
        const std::vector<double> sj = hex_scaled_jacobians(r.mesh);
        double min_sj = std::numeric_limits<double>::infinity(), mean = 0.0;
        Index inverted = 0;
        for (double q : sj) {
          min_sj = std::min(min_sj, q);
          mean += q;
          inverted += q <= 0.0;
        }
        mean /= static_cast<double>(std::max<std::size_t>(sj.size(), 1));
        row.cells = {c.name,
                     std::string(to_string(m)),
                     fmt::format("{}", r.projection.inverted_before),
                     r.projection.untangled ? "yes" : "no",
                     fixed(r.projection.min_quality, 3),
                     std::string(to_string(r.layers_method)),
                     fmt::format("{}", inverted),
                     fixed(min_sj, 3),
                     fixed(mean, 3),
                     fmt::format("{}", r.projection.iterations),
                     fixed(t, 3)};
      } catch (const Error& e) {
        std::string what = e.what();
        if (what.size() > 90) what = what.substr(0, 87) + "...";
        row.cells = {
            c.name, std::string(to_string(m)), fmt::format("failed: {}", what), "", "", "", "", "", "", "",
            ""};
      }
      rows.push_back(std::move(row));
      fmt::print(stderr, "  {} / {}: {} s\n", c.name, to_string(m), fixed(now_seconds() - t0, 2));
    }
  }
  return rows;
}

}  // namespace

/// The source tree's examples/: the first ancestor of the executable or of the working directory
/// that has examples/figure.msh (build folders sit inside the source tree).
fs::path find_examples() {
  std::error_code ec;
  for (fs::path start : {fs::canonical("/proc/self/exe", ec), fs::current_path(ec)})
    for (fs::path p = start; !p.empty(); p = p.parent_path()) {
      if (fs::exists(p / "examples" / "figure.msh", ec)) return p / "examples";
      if (p == p.root_path()) break;
    }
  return "examples";
}

int main(int argc, char** argv) {
  fs::path markdown, examples = find_examples();
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--markdown") && i + 1 < argc) {
      markdown = argv[++i];
    } else if (!std::strcmp(argv[i], "--examples") && i + 1 < argc) {
      examples = argv[++i];
    } else {
      fmt::print(stderr, "usage: bench_compare [--markdown FILE] [--examples DIR]\n");
      return 1;
    }
  }
  try {
    std::string sizes2, sizes3;
    const double t0 = now_seconds();
    const std::vector<Row> d = run_deform_cases(deform_cases(examples), sizes2);
    const std::vector<Row> s = run_sweep_cases(sweep_cases(), sizes3);
    std::string out;
    out += "### Deformation (2-D, hard handles, each method's defaults; time: the faster of two runs)\n\n";
    out += sizes2 + "\n";
    out += markdown_table({"case", "method", "inverted", "handle error", "min angle °", "min SJ", "mean SJ",
                           "area ratio", "ARAP distortion", "iterations", "time s"},
                          d);
    out += "\n### Sweeps (projection method; layers `auto`; untangling on, as in the library)\n\n";
    out += sizes3 + "\n";
    out += markdown_table(
        {"case", "projection", "end face inverted before untangling", "untangled", "end face min SJ",
         "layers", "inverted hexes", "min hex SJ", "mean hex SJ", "iterations", "time s"},
        s);
    out += fmt::format("\nTotal {:.1f} s.\n", now_seconds() - t0);
    fmt::print("{}", out);
    if (!markdown.empty()) {
      AtomicFile f(markdown);
      f.stream() << out;
      f.commit();
    }
  } catch (const Error& e) {
    fmt::print(stderr, "bench_compare: {}\n", e.what());
    return 2;
  }
  return 0;
}
