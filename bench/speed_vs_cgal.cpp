// rigidsweep against CGAL's Surface_mesh_deformation (issue 4, part 3) on the bar bend of
// bench_deform_bars (bar_case.hpp): both tools stop at a relative energy change < 1e-6 or after
// 100 iterations. Every (tool, size) runs in its own forked child, so each has its own peak memory
// and a crash of one does not end the table. docs/BENCHMARKS.md, "Speed against CGAL".
//   bench_speed_vs_cgal [--skip-cgal-above N] [--check-up-to N] [--tmp DIR] [--markdown] [N ...]
//   (vertex counts; default 10000 100000 1000000)
// CGAL is GPL: this program is the only place the project uses it (bench/CMakeLists.txt).
#include <CGAL/Deformation_Eigen_polar_closest_rotation_traits_3.h>
#include <CGAL/Eigen_solver_traits.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_deformation.h>
#include <CGAL/version.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "bar_case.hpp"
#include "util/index.hpp"
#include "util/peak_memory.hpp"
#include "util/stopwatch.hpp"

using namespace rigidsweep;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
using util::seconds_since;
using util::sz;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

constexpr double energy_tolerance = 1e-6;
constexpr int max_iterations = 100;

/// What one child reports through its pipe (plain data: it is copied byte by byte).
struct Figures {
  int ok = 0;
  char error[200] = {};
  char form[24] = {};
  char stop[24] = {};
  double setup = nan;   ///< everything before the first iteration (s)
  double factor = nan;  ///< the factorisation inside setup, where the tool reports it (s)
  double iter = nan;    ///< mean time of one iteration (s)
  double solve = nan;   ///< bare solve time one iteration needs (s): rigidsweep a solve pair, CGAL x+y+z
  double total = nan;   ///< deformation alone, from the solver object to the result (s)
  double whole = nan;   ///< read .obj + validate + handles + deform + write .obj (rigidsweep, s)
  int iterations = 0;
  int solves = 0;
  long inverted = -1;
  double max_abs_z = 0.0;  ///< CGAL solves z too: how far off the plane its result strayed
  int checked = 0;         ///< CGAL: deform(k, 0) on a fresh object compared with deform(100, 1e-6)
  double check_diff = nan;
  double check_seconds = nan;
  long free_vertices = 0;     ///< bare-solve run: unknowns of the Laplacian
  double peak_mib = nan;      ///< filled in by the parent (ru_maxrss of the child)
  double own_peak_mib = nan;  ///< the child's peak before extra work it did after its run
  double same_factor = nan;   ///< arap's child: the bare factorisation, done after its deform()
  double same_solve = nan;    ///< arap's child: the bare solve (median of 9), after its deform()
};

void set_text(char* dst, std::size_t cap, std::string_view s) {
  const std::size_t n = std::min(cap - 1, s.size());
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}

/// Runs f in a forked child; its Figures come back through a pipe, its peak RSS from wait4().
template <class F>
Figures in_child(F&& f) {
  std::fflush(stdout);
  std::fflush(stderr);
  int fd[2];
  if (pipe(fd) != 0) {
    Figures r;
    set_text(r.error, sizeof r.error, "pipe() failed");
    return r;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Figures r;
    try {
      r = f();
      r.ok = 1;
    } catch (const std::exception& e) {
      set_text(r.error, sizeof r.error, e.what());
    }
    const char* p = reinterpret_cast<const char*>(&r);
    std::size_t left = sizeof r;
    while (left > 0) {
      const ssize_t w = write(fd[1], p, left);
      if (w <= 0) break;
      p += w;
      left -= static_cast<std::size_t>(w);
    }
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  Figures r;
  std::size_t got = 0;
  if (pid > 0) {
    char* p = reinterpret_cast<char*>(&r);
    while (got < sizeof r) {
      const ssize_t n = read(fd[0], p + got, sizeof r - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
  }
  close(fd[0]);
  if (pid < 0) {
    set_text(r.error, sizeof r.error, "fork() failed");
    return r;
  }
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  if (got != sizeof r) {
    r = Figures{};
    set_text(r.error, sizeof r.error,
             WIFSIGNALED(status) ? fmt::format("the child died of signal {} ({})", WTERMSIG(status),
                                               strsignal(WTERMSIG(status)))
                                 : fmt::format("the child exited with status {}", WEXITSTATUS(status)));
  }
  r.peak_mib = std::isfinite(r.own_peak_mib) ? r.own_peak_mib : static_cast<double>(u.ru_maxrss) / 1024.0;
  return r;
}

/// Signed areas ≤ 0, counted the same way for both tools.
long count_inverted(const PolyMesh2& mesh, std::span<const Vec2> x) {
  long n = 0;
  for (const Face& f : mesh.faces) n += signed_area(f, x) <= 0.0 ? 1 : 0;
  return n;
}

// ---- rigidsweep ------------------------------------------------------------------------------

Figures run_rigidsweep(Method method, const fs::path& in, const fs::path& out,
                       InitialGuess initial = InitialGuess::automatic) {
  Figures r;
  const auto t_job = Clock::now();
  PolyMesh2 mesh = read_poly_mesh(in);
  validate_mesh(mesh);
  const auto handles = bar_case::bend(mesh);
  DeformOptions o;
  o.method = method;
  o.initial = initial;
  o.energy_tolerance = energy_tolerance;
  o.max_iterations = max_iterations;
  o.move_tolerance = 0.0;  // the energy rule alone, as CGAL's
  // Time per iteration from the callback's clock: the mean interval between the ends of
  // consecutive iterations, so the checks after the last one (inverted elements, area ratios)
  // are not spread over a run of few iterations.
  std::vector<Clock::time_point> ends;
  ends.reserve(static_cast<std::size_t>(max_iterations) + 1);
  o.on_iteration = [&ends](const IterationInfo&) {
    ends.push_back(Clock::now());
    return true;
  };
  const auto t0 = Clock::now();
  const DeformResult d = deform(mesh, handles, o);
  r.total = seconds_since(t0);
  PolyMesh2 result = mesh;
  result.points = d.positions;
  write_poly_mesh(out, result);
  r.whole = seconds_since(t_job);
  // The arap system is always the real cotangent Laplacian; direct/local-global is the paper's choice.
  set_text(r.form, sizeof r.form,
           method == Method::arap ? "cot-Laplacian"
           : d.direct_formulation ? "direct"
                                  : "local-global");
  set_text(r.stop, sizeof r.stop,
           d.stop_reason == StopReason::small_decrease   ? "energy"
           : d.stop_reason == StopReason::max_iterations ? "max-iter"
                                                         : to_string(d.stop_reason));
  r.setup = d.setup_seconds;
  r.iterations = d.iterations;
  r.iter = ends.size() >= 2 ? std::chrono::duration<double>(ends.back() - ends.front()).count() /
                                  static_cast<double>(ends.size() - 1)
                            : d.solve_seconds / std::max(d.iterations, 1);
  r.solves = d.linear_solves;
  r.solve = d.linear_solve_seconds / std::max(d.linear_solves, 1);
  r.inverted = count_inverted(mesh, d.positions);
  return r;
}

/// The floor of a local/global iteration: one solve with 2 right-hand sides on the CHOLMOD factor
/// of the real cotangent Laplacian with the handles eliminated.
Figures run_bare_solve(long n) {
  Figures r;
  const PolyMesh2 bar = bar_case::bar_with(n);
  const auto handles = bar_case::bend(bar);
  std::vector<Index> slot(bar.points.size(), 0);
  for (const Handle& h : handles) slot[sz(h.vertex)] = -1;
  Index n_free = 0;
  for (Index& s : slot)
    if (s == 0) s = n_free++;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(bar.faces.size() * 9);
  for (const Face& f : bar.faces) {
    for (int k = 0; k < 3; ++k) {
      const Index o = f[k], i = f.next(k), j = f.next(k, 2);
      const Vec2 a = bar.points[sz(i)] - bar.points[sz(o)], b = bar.points[sz(j)] - bar.points[sz(o)];
      const double w = 0.5 * a.dot(b) / (a.x() * b.y() - a.y() * b.x());  // ½ cot of the angle at o
      const Index si = slot[sz(i)], sj = slot[sz(j)];
      if (si >= 0) t.emplace_back(si, si, w);
      if (sj >= 0) t.emplace_back(sj, sj, w);
      if (si >= 0 && sj >= 0) t.emplace_back(std::max(si, sj), std::min(si, sj), -w);
    }
  }
  Eigen::SparseMatrix<double> lower(n_free, n_free);
  lower.setFromTriplets(t.begin(), t.end());
  SparseFactor factor;
  const auto t0 = Clock::now();
  factor.factorize(lower);
  r.factor = seconds_since(t0);
  std::vector<Complex> b(sz(n_free)), x(sz(n_free));
  for (Index v = 0; v < bar.n_vertices(); ++v)
    if (slot[sz(v)] >= 0) b[sz(slot[sz(v)])] = {bar.points[sz(v)].x(), bar.points[sz(v)].y()};
  std::vector<double> times;
  for (int rep = 0; rep < 9; ++rep) {
    const auto t1 = Clock::now();
    factor.solve(b, x);
    times.push_back(seconds_since(t1));
  }
  std::sort(times.begin(), times.end());
  r.solve = times[4];
  r.free_vertices = static_cast<long>(n_free);
  return r;
}

// ---- CGAL ------------------------------------------------------------------------------------

using Kernel = CGAL::Simple_cartesian<double>;
using Point3 = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point3>;

/// Counters of the instrumented CGAL traits (one run per process, so globals are fine).
struct CgalCounters {
  double factor_seconds = 0.0;
  double solve_seconds = 0.0;
  long solves = 0;
  long rotations = 0;
};
CgalCounters g_cgal;

/// The solver CGAL 5.5 picks by default with CGAL_EIGEN3_ENABLED (Eigen's SparseLU, COLAMD
/// ordering), timed.
using DefaultCgalSolver = CGAL::Eigen_solver_traits<
    Eigen::SparseLU<CGAL::Eigen_sparse_matrix<double>::EigenType, Eigen::COLAMDOrdering<int>>>;
struct TimedSolver : DefaultCgalSolver {
  using DefaultCgalSolver::linear_solver;
  bool factor(const Matrix& A, NT& D) {
    const auto t0 = Clock::now();
    const bool ok = DefaultCgalSolver::factor(A, D);
    g_cgal.factor_seconds += seconds_since(t0);
    return ok;
  }
  bool linear_solver(const Vector& B, Vector& X) {
    const auto t0 = Clock::now();
    const bool ok = DefaultCgalSolver::linear_solver(B, X);
    g_cgal.solve_seconds += seconds_since(t0);
    ++g_cgal.solves;
    return ok;
  }
};

/// CGAL's default closest-rotation traits, counting calls: the local step fits one rotation per
/// vertex of the region of solution and nothing else calls it, so calls / vertices = iterations
/// (deform() does not report how many it ran).
struct CountingRotations : CGAL::Deformation_Eigen_polar_closest_rotation_traits_3 {
  void compute_close_rotation(const Matrix& m, Matrix& R) {
    ++g_cgal.rotations;
    CGAL::Deformation_Eigen_polar_closest_rotation_traits_3::compute_close_rotation(m, R);
  }
};

SurfaceMesh to_surface_mesh(const PolyMesh2& bar) {
  SurfaceMesh sm;
  sm.reserve(static_cast<SurfaceMesh::size_type>(bar.n_vertices()),
             static_cast<SurfaceMesh::size_type>(3 * bar.n_faces()),
             static_cast<SurfaceMesh::size_type>(bar.n_faces()));
  for (const Vec2& p : bar.points) sm.add_vertex(Point3(p.x(), p.y(), 0.0));
  for (const Face& f : bar.faces) {
    const auto v = [&](int k) {
      return SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(f[k]));
    };
    if (sm.add_face(v(0), v(1), v(2)) == SurfaceMesh::null_face())
      throw std::runtime_error("CGAL's Surface_mesh refused a triangle");
  }
  return sm;
}

template <CGAL::Deformation_algorithm_tag Tag>
using CgalDeformation = CGAL::Surface_mesh_deformation<SurfaceMesh, CGAL::Default, CGAL::Default, Tag,
                                                       CGAL::Default, TimedSolver, CountingRotations>;

/// Sets up the deformation (ROI = every vertex, controls = both ends, targets) and factorises.
template <CGAL::Deformation_algorithm_tag Tag>
void set_up(CgalDeformation<Tag>& d, SurfaceMesh& sm, std::span<const Handle> handles) {
  d.insert_roi_vertices(sm.vertices().begin(), sm.vertices().end());
  for (const Handle& h : handles)
    d.insert_control_vertex(SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(h.vertex)));
  if (!d.preprocess()) throw std::runtime_error("CGAL's preprocess() (factorisation) failed");
  for (const Handle& h : handles)
    d.set_target_position(SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(h.vertex)),
                          Point3(h.position.x(), h.position.y(), 0.0));
}

template <CGAL::Deformation_algorithm_tag Tag>
Figures run_cgal(long n, bool check) {
  Figures r;
  const PolyMesh2 bar = bar_case::bar_with(n);
  const auto handles = bar_case::bend(bar);
  std::vector<Vec2> result(bar.points.size());
  {
    SurfaceMesh sm = to_surface_mesh(bar);
    g_cgal = {};
    const auto t0 = Clock::now();
    CgalDeformation<Tag> d(sm);
    set_up<Tag>(d, sm, handles);
    r.setup = seconds_since(t0);
    r.factor = g_cgal.factor_seconds;
    g_cgal.solves = 0;
    g_cgal.solve_seconds = 0.0;
    const auto t1 = Clock::now();
    d.deform(max_iterations, energy_tolerance);
    const double iterating = seconds_since(t1);
    r.total = seconds_since(t0);
    if (g_cgal.rotations % bar.n_vertices() != 0)
      throw std::runtime_error(fmt::format("{} rotation fits is not a multiple of the {} vertices",
                                           g_cgal.rotations, bar.n_vertices()));
    r.iterations = static_cast<int>(g_cgal.rotations / bar.n_vertices());
    r.iter = iterating / std::max(r.iterations, 1);
    r.solves = static_cast<int>(g_cgal.solves);
    r.solve = g_cgal.solve_seconds / std::max(r.iterations, 1);
    for (Index v = 0; v < bar.n_vertices(); ++v) {
      const Point3& p = sm.point(SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(v)));
      result[sz(v)] = Vec2(p.x(), p.y());
      r.max_abs_z = std::max(r.max_abs_z, std::abs(p.z()));
    }
  }
  set_text(r.form, sizeof r.form, "SparseLU");
  set_text(r.stop, sizeof r.stop, r.iterations < max_iterations ? "energy" : "max-iter");
  r.inverted = count_inverted(bar, result);
  if (check) {
    // The counted iterations, without the energy test, on a fresh object: must give the same mesh.
    SurfaceMesh sm = to_surface_mesh(bar);
    const auto t0 = Clock::now();
    CgalDeformation<Tag> d(sm);
    set_up<Tag>(d, sm, handles);
    d.deform(static_cast<unsigned>(r.iterations), 0.0);
    r.check_seconds = seconds_since(t0);
    double diff = 0.0;
    for (Index v = 0; v < bar.n_vertices(); ++v) {
      const Point3& p = sm.point(SurfaceMesh::Vertex_index(static_cast<SurfaceMesh::size_type>(v)));
      diff = std::max(diff, (Vec2(p.x(), p.y()) - result[sz(v)]).cwiseAbs().maxCoeff());
    }
    r.checked = 1;
    r.check_diff = diff;
  }
  return r;
}

// ---- report ----------------------------------------------------------------------------------

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string num(double v, int digits) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "-";
}

std::vector<std::string> g_markdown;  // rows for docs/BENCHMARKS.md (--markdown)

void print_row(long n, std::string_view name, const Figures& r) {
  if (r.ok)
    g_markdown.push_back(fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0f} |", n, name, r.form,
        num(r.setup, 3), num(r.factor, 3), num(1e3 * r.iter, 2), r.iterations, r.stop, num(1e3 * r.solve, 2),
        num(r.iter / r.solve, 2), num(r.total, 2), num(r.whole, 2), r.inverted, r.peak_mib));
  else
    g_markdown.push_back(
        fmt::format("| {} | {} | failed: {} | | | | | | | | | | | {:.0f} |", n, name, r.error, r.peak_mib));
  if (!r.ok) {
    fmt::print("  {:<25} FAILED: {} (peak {:.0f} MiB)\n", name, r.error, r.peak_mib);
    return;
  }
  fmt::print("  {:<25} {:>13} {:>9} {:>9} {:>9} {:>6} {:>8} {:>9} {:>10} {:>9} {:>9} {:>8} {:>9.0f}\n", name,
             r.form, num(r.setup, 3), num(r.factor, 3), num(1e3 * r.iter, 2), r.iterations, r.stop,
             num(1e3 * r.solve, 2), num(r.iter / r.solve, 2), num(r.total, 2), num(r.whole, 2), r.inverted,
             r.peak_mib);
}

void print_ratio(std::string_view a_name, const Figures& a, std::string_view b_name, const Figures& b) {
  if (!a.ok || !b.ok) return;
  fmt::print("  {} / {}: total {:.1f}x", a_name, b_name, a.total / b.total);
  if (std::isfinite(b.whole)) fmt::print(" (against the whole job {:.1f}x)", a.total / b.whole);
  fmt::print(", setup {:.1f}x, per iteration {:.1f}x, iterations {} / {}\n", a.setup / b.setup,
             a.iter / b.iter, a.iterations, b.iterations);
}

long parse_count(const char* s) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < 0) {
    fmt::print(stderr, "'{}' is not a vertex count (see --help)\n", s);
    std::exit(2);
  }
  return v;
}

long arg_number(int& i, int argc, char** argv) {
  if (i + 1 >= argc) {
    fmt::print(stderr, "{} needs a number\n", argv[i]);
    std::exit(2);
  }
  return parse_count(argv[++i]);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes;
  long skip_cgal_above = std::numeric_limits<long>::max();
  long check_up_to = 200000;
  bool markdown = false;
  fs::path tmp = fs::temp_directory_path() / fmt::format("rigidsweep_speed_vs_cgal_{}", getpid());
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--skip-cgal-above")
      skip_cgal_above = arg_number(i, argc, argv);
    else if (a == "--check-up-to")
      check_up_to = arg_number(i, argc, argv);
    else if (a == "--tmp" && i + 1 < argc)
      tmp = fs::path(argv[++i]) / fmt::format("rigidsweep_speed_vs_cgal_{}", getpid());
    else if (a == "--markdown")
      markdown = true;
    else if (a == "-h" || a == "--help") {
      fmt::print(
          "usage: {} [--skip-cgal-above N] [--check-up-to N] [--tmp DIR] [--markdown] [N ...]\n"
          "  N: vertex counts of the 4:1 bar (default 10000 100000 1000000)\n"
          "  --skip-cgal-above N: no CGAL runs for bars with more than N vertices\n"
          "  --check-up-to N: rerun CGAL with deform(k, 0) up to N vertices (default 200000)\n"
          "  --tmp DIR: where the .obj files of the whole-job runs go (default: the temp dir)\n"
          "  --markdown: also print the rows as a Markdown table at the end\n",
          argv[0]);
      return 0;
    } else {
      sizes.push_back(parse_count(argv[i]));
    }
  }
  if (sizes.empty()) sizes = {10000, 100000, 1000000};
  fs::create_directories(tmp);

  fmt::print("rigidsweep vs CGAL {} Surface_mesh_deformation: 4:1 bar, left end fixed, right end bent 90°\n",
             CGAL_VERSION_STR);
  fmt::print(
      "stop: relative energy change < {:g} or {} iterations; CGAL: Eigen {}.{}.{} SparseLU (COLAMD), "
      "ROI = all vertices, z = 0\n",
      energy_tolerance, max_iterations, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  fmt::print("load average at start: {}   (hardware threads: {})\n", load_average(),
             sysconf(_SC_NPROCESSORS_ONLN));

  for (long n : sizes) {
    // Mesh facts and the input file of the whole-job runs, made in a child to keep this process small.
    const fs::path in = tmp / fmt::format("bar_{}.obj", n), out = tmp / fmt::format("bar_{}_out.obj", n);
    long counts[3] = {0, 0, 0};
    {
      int fd[2];
      if (pipe(fd) != 0) return 1;
      std::fflush(stdout);
      const pid_t pid = fork();
      if (pid == 0) {
        close(fd[0]);
        const PolyMesh2 bar = bar_case::bar_with(n);
        const long c[3] = {static_cast<long>(bar.n_vertices()), static_cast<long>(bar.n_faces()),
                           static_cast<long>(bar_case::bend(bar).size())};
        write_poly_mesh(in, bar);
        if (write(fd[1], c, sizeof c) != static_cast<ssize_t>(sizeof c)) _exit(1);
        _exit(0);
      }
      close(fd[1]);
      if (read(fd[0], counts, sizeof counts) != static_cast<ssize_t>(sizeof counts)) counts[0] = -1;
      close(fd[0]);
      int status = 0;
      waitpid(pid, &status, 0);
      if (counts[0] < 0) {
        fmt::print("n = {}: could not make the bar\n", n);
        continue;
      }
    }
    const bool with_cgal = counts[0] <= skip_cgal_above;
    const bool check = counts[0] <= check_up_to;
    fmt::print("\n== {} vertices, {} triangles, {} handle vertices ==\n", counts[0], counts[1], counts[2]);
    fmt::print("  {:<25} {:>13} {:>9} {:>9} {:>9} {:>6} {:>8} {:>9} {:>10} {:>9} {:>9} {:>8} {:>9}\n", "tool",
               "form/solver", "setup s", "factor s", "iter ms", "iters", "stop", "solve ms", "iter/solve",
               "total s", "job s", "inverted", "peak MiB");
    // arap first, while the machine's free memory is least fragmented: after the paper runs'
    // gigabytes arap got fewer huge pages and ran slower (docs/BENCHMARKS.md, "Why arap runs first").
    // arap's child also times the bare solve once its deform() has returned (its Deformer gone),
    // in the same process and memory state: the floor the iteration is compared with.
    const Figures arap = in_child([&] {
      Figures r = run_rigidsweep(Method::arap, in, out);
      r.own_peak_mib = util::peak_rss_mib();
      const Figures b = run_bare_solve(n);
      r.same_factor = b.factor;
      r.same_solve = b.solve;
      return r;
    });
    print_row(counts[0], "rigidsweep arap", arap);
    // Right after arap, before CGAL's minutes: this machine drifts by tens of percent over minutes.
    const Figures bare = in_child([&] { return run_bare_solve(n); });
    const Figures paper = in_child([&] { return run_rigidsweep(Method::paper, in, out); });
    print_row(counts[0], "rigidsweep paper", paper);
    // The paper's method from arap's start (docs/DEFORM.md, "Initial guess"): its own factor only.
    const Figures guided =
        in_child([&] { return run_rigidsweep(Method::paper, in, out, InitialGuess::guided); });
    print_row(counts[0], "rigidsweep paper, guided", guided);
    Figures orig, sre;
    if (with_cgal) {
      orig = in_child([&] { return run_cgal<CGAL::ORIGINAL_ARAP>(n, check); });
      print_row(counts[0], "CGAL ORIGINAL_ARAP", orig);
      sre = in_child([&] { return run_cgal<CGAL::SRE_ARAP>(n, check); });
      print_row(counts[0], "CGAL SRE_ARAP", sre);
    } else {
      fmt::print("  CGAL skipped (--skip-cgal-above {})\n", skip_cgal_above);
    }
    if (bare.ok)
      fmt::print(
          "  bare solve: CHOLMOD factor of the real cotangent Laplacian, handles eliminated ({} unknowns), "
          "2 right-hand sides: factor {:.3f} s, solve {:.2f} ms (median of 9), peak {:.0f} MiB\n",
          bare.free_vertices, bare.factor, 1e3 * bare.solve, bare.peak_mib);
    else
      fmt::print("  bare solve FAILED: {}\n", bare.error);
    if (arap.ok && std::isfinite(arap.same_solve))
      fmt::print(
          "  bare solve in arap's process, after its deform(): factor {:.3f} s, solve {:.2f} ms (median of "
          "9)\n",
          arap.same_factor, 1e3 * arap.same_solve);
    if (paper.ok && arap.ok && bare.ok)
      fmt::print(
          "  rigidsweep per iteration / bare solve: paper {:.2f}, paper guided {:.2f}, arap {:.2f} "
          "(arap / the bare solve in its own process: {:.2f})\n",
          paper.iter / bare.solve, guided.iter / bare.solve, arap.iter / bare.solve,
          arap.iter / arap.same_solve);
    if (with_cgal) {
      fmt::print("  ratios CGAL / rigidsweep:\n");
      print_ratio("ORIGINAL_ARAP", orig, "paper", paper);
      print_ratio("ORIGINAL_ARAP", orig, "paper (guided start)", guided);
      print_ratio("ORIGINAL_ARAP", orig, "arap", arap);
      print_ratio("SRE_ARAP", sre, "paper", paper);
      print_ratio("SRE_ARAP", sre, "arap", arap);
      for (const auto& [name, r] : {std::pair{"ORIGINAL_ARAP", &orig}, std::pair{"SRE_ARAP", &sre}}) {
        if (!r->ok) continue;
        fmt::print("  CGAL {}: result off the plane by at most {:.1e}", name, r->max_abs_z);
        if (r->checked)
          fmt::print(
              "; deform({}, 0) on a fresh object: max |difference| {:.1e} from deform({}, {:g}) ({:.2f} s)",
              r->iterations, r->check_diff, max_iterations, energy_tolerance, r->check_seconds);
        fmt::print("\n");
      }
    }
    std::error_code ec;
    fs::remove(in, ec);
    fs::remove(out, ec);
  }
  fmt::print("\nload average at the end: {}\n", load_average());
  if (markdown) {
    fmt::print(
        "\n| vertices | tool | form/solver | setup s | factor s | iter ms | iters | stop | solve ms | "
        "iter/solve "
        "| total s | job s | inverted | peak MiB "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const std::string& row : g_markdown) fmt::print("{}\n", row);
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}
