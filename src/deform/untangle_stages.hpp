// The stages of the untangler (docs/UNTANGLE.md), private to the deform floor: the validity
// predicates they share, the boundary obstructions (untangle_obstructions.cpp), the local kernel
// moves (untangle_local.cpp), the global energy (untangle_energy.cpp) and the Newton solver
// (untangle_newton.cpp); untangle.cpp is the driver. Tests include this header for the energy.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <chrono>
#include <limits>
#include <optional>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <span>
#include <string>
#include <vector>

#include "util/index.hpp"

namespace rigidsweep {

namespace detail {
/// The per-triangle energy f_ε(J) = (tr JᵀJ + λ(det²J + 1)) / χ(det J, ε), χ(D, ε) = (D +
/// sqrt(ε² + D²)) / 2, with its gradient and Hessian with respect to (J00, J01, J10, J11) when
/// the pointers are not null.
double untangle_energy(const Eigen::Matrix2d& J, double eps, double lambda, Eigen::Vector4d* grad,
                       Eigen::Matrix4d* hess);
/// χ(D, ε), evaluated without cancellation for D < 0.
double untangle_chi(double det, double eps);
}  // namespace detail

namespace untangling {

inline double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return cross2(b - a, c - a);
}

/// A corner triple (p, n, q): the corner vertex, the next and the previous vertex of the face. It
/// is valid iff the triangle (p, n, q) is counter-clockwise. A triangle has one distinct triple.
struct Triple {
  Index p, n, q;
};
inline int n_triples(const Face& f) {
  return f.size() == 3 ? 1 : 4;
}
inline Triple triple(const Face& f, int k) {
  return {f[k], f.next(k), f.prev(k)};
}

inline bool triple_valid(const Triple& t, std::span<const Vec2> x) {
  return orient(x[util::sz(t.p)], x[util::sz(t.n)], x[util::sz(t.q)]) > 0.0;  // false for NaN too
}

bool face_valid(const Face& f, std::span<const Vec2> x);
std::vector<Index> invalid_faces(const PolyMesh2& mesh, std::span<const Vec2> x);

/// Checks x and the fixed ids against the mesh; returns the fixed mask (1 = fixed).
/// \throw InvalidInputError, InvalidMeshError as untangle() documents
std::vector<char> check_and_mask(const PolyMesh2& mesh, std::span<const Vec2> x,
                                 std::span<const Index> fixed);

// ---- boundary obstructions (untangle_obstructions.cpp) -------------------------------------------

std::vector<BoundaryObstruction> find_obstructions(const PolyMesh2& mesh, const MeshTopology& topo,
                                                   std::span<const Vec2> x, const std::vector<char>& fixed);
/// The first obstruction's message with a count of the others (\pre obs is not empty).
std::string summarise_obstructions(const std::vector<BoundaryObstruction>& obs);

// ---- local kernel moves (untangle_local.cpp) -----------------------------------------------------

/// The positions of v that make every corner triple containing v valid: an intersection of open
/// half-planes, clipped by a box around the star. Empty when the kernel is.
std::vector<Vec2> star_kernel(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x,
                              Index v);
/// Centroid of a convex polygon with positive area (relative to its extent), or nothing.
std::optional<Vec2> polygon_centroid(const std::vector<Vec2>& poly);
/// Moves free vertices of invalid faces to the centroid of their star's kernel, at most `passes`
/// sweeps; marks them in `moved`. Returns the number of moves.
int local_pass(const PolyMesh2& mesh, const MeshTopology& topo, std::vector<Vec2>& x,
               const std::vector<char>& fixed, int passes, std::vector<char>& moved);

// ---- the global energy (untangle_energy.cpp) -----------------------------------------------------

/// One (corner) triangle of the energy: J = X G with X = [x_v0 x_v1 x_v2] (2x3).
struct Simplex {
  std::array<Index, 3> v;
  Eigen::Matrix<double, 3, 2> G;
  double w;
};

/// The optimised vertices, the energy's simplices and the pattern of its Hessian.
struct Region {
  std::vector<Index> verts;  // optimised vertices
  std::vector<Index> dof;    // per mesh vertex: slot in verts or -1
  std::vector<Simplex> simplices;
  double weight_sum = 0.0;
  Eigen::SparseMatrix<double> H;          // lower triangle
  std::vector<std::array<int, 21>> hpos;  // per simplex: value slot of local entry (i >= j), -1 if fixed
  std::vector<int> diag;                  // value slot of each diagonal entry
};

/// The simplices of the faces touching R's vertices, with reference shapes of kind `ref`.
void build_simplices(const PolyMesh2& mesh, std::span<const Vec2> x, Region& R, UntangleReference ref);
/// R.H's pattern (lower triangle) and the slots that evaluate() scatters into.
void build_pattern(Region& R);

/// Projects a per-simplex Hessian with respect to vec J onto the PSD cone (closed form).
Eigen::Matrix4d project_psd(const Eigen::Matrix4d& H, const Eigen::Matrix2d& J);

struct Eval {
  double energy = 0.0;  // normalised by the reference area
  double min_det = std::numeric_limits<double>::infinity();
  Index n_bad = 0;  // simplices with det J <= 0
};

/// Energy (and gradient / PSD Hessian into R.H when asked) of the region at x.
Eval evaluate(Region& R, std::span<const Vec2> x, double eps, double lambda, Eigen::VectorXd* grad,
              bool hessian);

// ---- the Newton solver (untangle_newton.cpp) ---------------------------------------------------

/// The wall-clock limit of one untangle() call.
struct Budget {
  std::chrono::steady_clock::time_point t0;
  double max_seconds = 0.0;
  bool out() const;
};

enum class RegionStop { converged, not_converged, interrupted, time_limit };

struct RegionOutcome {
  RegionStop stop = RegionStop::not_converged;
  double energy = 0.0;
};

/// The outer loop of Garanzha et al. 2021 (their ε update) around damped Newton iterations on R;
/// counts iterations into res. patience > 0: give up once the count of non-positive triangles has
/// not fallen for that many outer iterations.
RegionOutcome solve_region(const PolyMesh2& mesh, std::vector<Vec2>& x, Region& R, const UntangleOptions& opt,
                           const Budget& budget, UntangleResult& res, int patience);

}  // namespace untangling
}  // namespace rigidsweep
