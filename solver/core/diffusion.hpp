#pragma once
// The low-order correction of DSA: after a sweep, the change r of the scalar flux drives
//   -div(D grad e) + sigma_a e = sigma_s r,   D = 1 / (3 (sigma_t - g sigma_s)),
// and e is added to the scalar flux. The correction only accelerates if its discrete
// diffusion operator is consistent with the transport scheme it corrects: a textbook
// cell-centred seven-point operator over-corrects the modes that the sweep already
// damps, and diverges once cells are a few mean free paths thick (Fourier factor ~4e3
// at sigma dx = 100 with diamond). Each spatial scheme therefore gets its own form,
// each the P1 limit of its transport discretization (docs/physics.md, "DSA"):
//
//  * diamond -> VertexDiffusion: unknowns on cell vertices; a cell's value is the mean
//    of its corners (diamond's cell value is the mean of its faces), its gradient the
//    difference of its face means. Fourier symbol sigma_a + sum_a (4D/h^2) tan^2(t/2):
//    the checkerboard that diamond annihilates gets no correction.
//  * step -> UpwindDiffusion: cell unknowns; the partial currents phi/4 that upwinding
//    exchanges across every face (conductance area/4, independent of sigma) plus
//    G^T D G with the centred cell gradient G (a five-point stencil per axis). Symbol
//    sigma_a + sum_a [(1 - cos t)/(2h) + D sin^2(t)/h^2].
//
// With c = 0.9999 the spectral radius of SI + DSA stays below 0.26 for sigma dx from
// 0.01 to 100, 1D to 3D, for both (tests/stability/dsa_test.cpp: Fourier analysis and
// measured rates).
// Vacuum, isotropic and beam faces carry the error's vacuum condition (no inflow);
// reflective faces mirror; periodic faces wrap. Bins are independent.

#include <cstddef>
#include <memory>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

/// The coefficients of the error equation per [bin][cell]: sigma_a (+ extra removal) and D.
struct DiffusionCoefficients {
  std::size_t bins = 0;
  std::vector<double> removal, diffusion;
  /// From the materials; `extra_removal` ([bin][cell], may be null) adds to sigma_a and
  /// sigma_t, e.g. the 1/(v dt) of a time step. In voids D is capped at `extent` (the
  /// domain's largest side: sigma_tr >= 1 / (3 L)), so that the operator stays finite
  /// where the diffusion picture does not hold anyway.
  static DiffusionCoefficients of(const MaterialFields& materials,
                                  const std::vector<double>* extra_removal, double extent);
};

/// Solves the error equation for the cells of one grid or of one rank's block.
class DiffusionSolver {
 public:
  virtual ~DiffusionSolver();
  /// The correction e per [bin][cell] for the right-hand side rhs per [bin][cell]
  /// (sigma_s r times the cell volume), to `tolerance` (relative residual) where the
  /// solve iterates. Returns the iterations summed over bins (1 per bin for a direct
  /// solve). Call from one thread: PETSc is not thread-safe (products thread themselves).
  virtual int solve(const double* rhs, double* e, double tolerance) const = 0;
};

class DiffusionOperator : public DiffusionSolver {
 public:
  /// The form consistent with `scheme` on the whole grid (D capped at its extent).
  static std::unique_ptr<DiffusionOperator> make(
      SpatialScheme scheme, const mesh::StructuredGrid& grid, const MaterialFields& materials,
      const std::array<BoundarySpec, 6>& boundaries,
      const std::vector<double>* extra_removal = nullptr);
  static std::unique_ptr<DiffusionOperator> make(SpatialScheme scheme,
                                                 const mesh::StructuredGrid& grid,
                                                 DiffusionCoefficients coefficients,
                                                 const std::array<BoundarySpec, 6>& boundaries);
  ~DiffusionOperator() override;
  DiffusionOperator(const DiffusionOperator&) = delete;
  DiffusionOperator& operator=(const DiffusionOperator&) = delete;

  /// In 1D a banded direct solve per bin (factored once); else per bin
  /// Jacobi-preconditioned conjugate gradients — PETSc's KSP, options prefix "diffusion_".
  int solve(const double* rhs, double* e, double tolerance) const override;

  /// y = A x on the operator's own unknowns (cells or vertices), bin `bin`.
  virtual void apply(std::size_t bin, const double* x, double* y) const = 0;
  std::size_t unknowns() const { return unknowns_; }
  /// Whether the unknowns sit on the cells' vertices ((n + 1) per axis) or in the cells.
  virtual bool on_vertices() const = 0;
  /// Cell right-hand side -> unknowns' right-hand side, and the unknowns' solution -> the
  /// cell correction (transposes of each other; identity for cell unknowns).
  virtual void restrict_rhs(const double* cell_rhs, double* rhs) const = 0;
  virtual void prolong(const double* solution, double* cell_e) const = 0;
  /// Diagonal of A for bin `bin`, one value per unknown.
  const double* diagonal_of(std::size_t bin) const { return diagonal_.data() + bin * unknowns_; }

 protected:
  DiffusionOperator(const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
                    const std::array<BoundarySpec, 6>& boundaries);
  /// Call last in a derived constructor: fills the diagonal and the 1D factorization.
  void finish(std::size_t unknowns, int half_bandwidth);
  virtual void diagonal(std::size_t bin, double* d) const = 0;

  /// Kinds of face the error equation sees.
  bool periodic(int axis) const { return periodic_[axis]; }
  bool reflective(int face) const { return reflective_[face]; }

  const mesh::StructuredGrid& grid_;
  std::size_t cells_, bins_;
  std::vector<double> removal_;    // [bin][cell] sigma_a (+ extra)
  std::vector<double> diffusion_;  // [bin][cell] D

 private:
  void banded_solve(std::size_t bin, double* x) const;

  std::size_t unknowns_ = 0;
  std::array<bool, 3> periodic_{};
  std::array<bool, 6> reflective_{};
  std::vector<double> diagonal_;  // [bin][unknown]
  int half_bandwidth_ = 0;        // > 0: 1D, solved directly
  std::vector<double> band_;      // [bin][unknown][2k+1] LU factors of the band
  struct KrylovSolver;            // PETSc's objects (diffusion.cpp), made by the first solve
  mutable std::unique_ptr<KrylovSolver> krylov_;
};

/// The two forms (diffusion_vertex.cpp, diffusion_upwind.cpp); make() picks one.
std::unique_ptr<DiffusionOperator> make_vertex_diffusion(
    const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
    const std::array<BoundarySpec, 6>& boundaries);
std::unique_ptr<DiffusionOperator> make_upwind_diffusion(
    const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
    const std::array<BoundarySpec, 6>& boundaries);

}  // namespace ordinate
