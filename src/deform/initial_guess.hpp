#pragma once
// The starts of the Deformer's iterations (InitialGuess; docs/DEFORM.md): the rule that picks one
// when the options leave it to the method, each start, and the rule that keeps the similarity
// start instead when it folds fewer elements. Internal to src/deform.
#include <functional>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <vector>

#include "huge_pages.hpp"
#include "method_energy.hpp"

namespace rigidsweep::detail {

/// What the starts read of the Deformer: the mesh, its components and handles.
struct StartInputs {
  const PolyMesh2& rest;
  std::span<const Complex> s_rest;   ///< rest positions
  std::span<const Complex> s_ref;    ///< the reference shape of the energies
  std::span<const Index> component;  ///< vertex -> connected component
  Index n_components = 0;
  std::span<const Index> handles;
  std::span<const Index> handle_slot;  ///< vertex -> index in handles, or −1
  double diag = 1.0;                   ///< rest bounding-box diagonal
  const DeformOptions& opt;
};

/// Solves one constrained system: right-hand side (overwritten), handle values, result.
using SystemSolve = std::function<void(std::span<Complex>, std::span<const Complex>, std::span<Complex>)>;

/// The systems a start may solve with: the method's own and, built on first use, those of
/// E_SIIV and of the cotangent Laplacian (arap's).
struct StartSystems {
  MethodEnergy& energy;  ///< the method's energy (the guided start sets its local variables)
  const EnergyTerms& terms;
  SystemSolve main, siiv, arap;
};

/// Whether every component holds at least k handles.
bool every_component_has(const StartInputs& in, Index k);

/// The guess InitialGuess::automatic stands for (and previous without a previous result).
/// \throw HandleError for the SIIV start without two handles in every component
InitialGuess resolve_initial_guess(const StartInputs& in, InitialGuess guess, bool have_previous);

/// The start `guess` (resolved) for targets `tc` (complex, per handle); `previous` is read by
/// InitialGuess::previous. A guided or harmonic start that folds elements is replaced by the
/// similarity start if that folds fewer. Handles are not yet placed on their targets.
HugeVector<Complex> initial_guess(const StartInputs& in, InitialGuess guess, bool iterative,
                                  std::span<const Vec2> targets, std::span<const Complex> tc,
                                  std::span<const Vec2> previous, StartSystems& systems);

/// Elements not valid at z: the rule of quality/planar.hpp's is_valid_element (a non-positive
/// signed area; for quads any corner that is not strictly convex), on the complex positions.
Index count_invalid(const PolyMesh2& mesh, std::span<const Complex> z);

}  // namespace rigidsweep::detail
