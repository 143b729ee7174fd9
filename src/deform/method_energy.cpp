#include "method_energy.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "parallel.hpp"

namespace rigidsweep::detail {
namespace {

/// E_SIIV + ω E_EL. The elastic part is the same in both forms; the SIIV part (its matrix, its
/// local step, its share of the right-hand side) is the form's.
class Paper : public MethodEnergy {
public:
  Paper(EnergyTerms& t, double omega, std::string_view name, bool local_global)
      : MethodEnergy(t, {.name = name,
                         .real_system = local_global,
                         .uses_siiv = true,
                         .iterative = true,
                         .direct_formulation = !local_global}),
        omega_(omega) {}
  void assemble(HermitianAccumulator& acc) const final {
    add_siiv(acc);
    t_.elastic.add_laplacian(acc, omega_);
  }
  double local_step(std::span<const Complex> z) final {
    return siiv_step(z) + omega_ * t_.elastic.fit_maps(z, L_);
  }
  void rhs(std::span<Complex> rhs) const final {
    std::fill(rhs.begin(), rhs.end(), Complex(0.0));
    add_siiv_rhs(rhs);
    t_.elastic.add_rhs(L_, rhs, omega_);
  }
  void set_similarities(const SimilarityField& field) override {
    L_.resize(t_.mesh->faces.size());
    parallel_ranges(L_.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t t = lo; t < hi; ++t) {
        const Complex a = field.element(t);
        L_[t] << a.real(), -a.imag(), a.imag(), a.real();
      }
    });
  }

protected:
  virtual void add_siiv(HermitianAccumulator& acc) const = 0;
  /// The SIIV energy at z, after fitting the form's local variables.
  virtual double siiv_step(std::span<const Complex> z) = 0;
  virtual void add_siiv_rhs(std::span<Complex>) const {}

private:
  double omega_;
  HugeVector<Eigen::Matrix2d> L_;  // per element
};

/// The complex-Hermitian direct form: only the elastic maps iterate.
class PaperDirect final : public Paper {
public:
  PaperDirect(EnergyTerms& t, double omega) : Paper(t, omega, "paper direct", false) {}

private:
  void add_siiv(HermitianAccumulator& acc) const override { t_.siiv.add_direct(acc, 1.0); }
  double siiv_step(std::span<const Complex> z) override { return t_.siiv.energy(z); }
};

/// The local/global form: one similarity per SIIV corner too, and a real Laplacian.
class PaperLocalGlobal final : public Paper {
public:
  PaperLocalGlobal(EnergyTerms& t, double omega) : Paper(t, omega, "paper local/global", true) {}
  void set_similarities(const SimilarityField& field) override {
    Paper::set_similarities(field);
    S_.resize(t_.siiv.size());
    parallel_ranges(t_.siiv.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t i = lo; i < hi; ++i) S_[i] = field.corner(i);
    });
  }

private:
  void add_siiv(HermitianAccumulator& acc) const override { t_.siiv.add_local_global(acc, 1.0); }
  double siiv_step(std::span<const Complex> z) override { return t_.siiv.fit_similarities(z, S_); }
  void add_siiv_rhs(std::span<Complex> rhs) const override { t_.siiv.add_local_global_rhs(S_, rhs, 1.0); }

  HugeVector<Complex> S_;  // per SIIV corner
};

/// E_SIIV alone: one complex solve.
class Siiv final : public MethodEnergy {
public:
  explicit Siiv(EnergyTerms& t)
      : MethodEnergy(t, {.name = "siiv", .real_system = false, .uses_siiv = true}) {}
  void assemble(HermitianAccumulator& acc) const override { t_.siiv.add_direct(acc, 1.0); }
  double local_step(std::span<const Complex> z) override { return t_.siiv.energy(z); }
};

/// E_EL with rotations: classic local/global ARAP, the rotations kept as unit complex numbers.
class Arap final : public MethodEnergy {
public:
  explicit Arap(EnergyTerms& t) : MethodEnergy(t, {.name = "arap", .iterative = true}) {}
  void assemble(HermitianAccumulator& acc) const override { t_.elastic.add_laplacian(acc, 1.0); }
  double local_step(std::span<const Complex> z) override { return t_.elastic.fit_rotations(z, R_); }
  void rhs(std::span<Complex> rhs) const override {
    std::fill(rhs.begin(), rhs.end(), Complex(0.0));
    t_.elastic.add_rhs(std::span<const Complex>(R_), rhs, 1.0);
  }
  void set_similarities(const SimilarityField& field) override {
    R_.resize(t_.mesh->faces.size());
    parallel_ranges(R_.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t t = lo; t < hi; ++t) R_[t] = field.element(t);
    });
  }

private:
  HugeVector<Complex> R_;  // per element
};

/// The uniform (Tutte) Laplacian of the edges: one real solve, no energy reported.
class Laplace final : public MethodEnergy {
public:
  explicit Laplace(EnergyTerms& t) : MethodEnergy(t, {.name = "laplace"}) {}
  void assemble(HermitianAccumulator& acc) const override {
    std::vector<std::pair<Index, Index>> edges;
    for (const Face& f : t_.mesh->faces)
      for (int k = 0; k < f.size(); ++k)
        edges.emplace_back(std::min(f[k], f.next(k)), std::max(f[k], f.next(k)));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (auto [i, j] : edges) acc.add_edge(i, j, 1.0);
  }
  double local_step(std::span<const Complex>) override { return 0.0; }
};

}  // namespace

void MethodEnergy::rhs(std::span<Complex> rhs) const {
  std::fill(rhs.begin(), rhs.end(), Complex(0.0));
}
void MethodEnergy::set_similarities(const SimilarityField&) {}

std::unique_ptr<MethodEnergy> make_energy(Method method, Formulation formulation, double omega,
                                          EnergyTerms& terms) {
  switch (method) {
    case Method::siiv:
      return std::make_unique<Siiv>(terms);
    case Method::arap:
      return std::make_unique<Arap>(terms);
    case Method::laplace:
      return std::make_unique<Laplace>(terms);
    default:
      if (formulation == Formulation::local_global) return std::make_unique<PaperLocalGlobal>(terms, omega);
      return std::make_unique<PaperDirect>(terms, omega);
  }
}

}  // namespace rigidsweep::detail
