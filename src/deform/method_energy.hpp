#pragma once
// One object per energy the Deformer minimises (docs/METHOD.md §4): the quadric's matrix, the
// local step that fits the local variables (rotations, area-preserving maps, corner
// similarities) and the global step's right-hand side. The Deformer factorises assemble() once
// and alternates local_step() and rhs() with solves. Internal to src/deform.
#include <functional>
#include <memory>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <string_view>

#include "assembly.hpp"
#include "elastic.hpp"
#include "huge_pages.hpp"
#include "siiv.hpp"

namespace rigidsweep::detail {

/// The terms the energies are made of, built on the reference shape.
struct EnergyTerms {
  const PolyMesh2* mesh = nullptr;
  SiivTerm siiv;
  ElasticTerm elastic;
};

/// Similarities (as complex numbers z ↦ a z) per element and per SIIV corner.
struct SimilarityField {
  std::function<Complex(std::size_t)> element, corner;
};

/// What the machinery around an energy needs to know of it.
struct EnergyTraits {
  std::string_view name;
  /// Real: x and y solved apart with one real factor; else one complex-Hermitian system.
  bool real_system = true;
  bool uses_siiv = false;
  /// Local steps alternate with global solves; else one solve gives the minimiser.
  bool iterative = false;
  /// False for the local/global form of the paper's energy.
  bool direct_formulation = true;
};

class MethodEnergy {
public:
  /// \pre `terms` outlives the energy
  MethodEnergy(EnergyTerms& terms, EnergyTraits traits) : t_(terms), traits_(traits) {}
  virtual ~MethodEnergy() = default;
  std::string_view name() const noexcept { return traits_.name; }
  bool real_system() const noexcept { return traits_.real_system; }
  bool uses_siiv() const noexcept { return traits_.uses_siiv; }
  bool iterative() const noexcept { return traits_.iterative; }
  bool direct_formulation() const noexcept { return traits_.direct_formulation; }
  /// Adds the quadric's matrix.
  virtual void assemble(HermitianAccumulator& acc) const = 0;
  /// Fits the local variables at z and returns the energy at z (constraint penalties excluded).
  virtual double local_step(std::span<const Complex> z) = 0;
  /// The global step's right-hand side for the current local variables (overwrites `rhs`).
  virtual void rhs(std::span<Complex> rhs) const;
  /// Sets the local variables to a field of similarities (the guided start).
  virtual void set_similarities(const SimilarityField& field);

protected:
  EnergyTerms& t_;

private:
  EnergyTraits traits_;
};

/// The energy of `method` (paper, siiv, arap or laplace) in `formulation` (direct or
/// local_global; paper only) with elastic weight ω, on `terms`, which must outlive it.
std::unique_ptr<MethodEnergy> make_energy(Method method, Formulation formulation, double omega,
                                          EnergyTerms& terms);

}  // namespace rigidsweep::detail
