#include "solver/core/diffusion.hpp"

#include <petscksp.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/petsc_util.hpp"
#include "solver/linear/shell_cg.hpp"

namespace ordinate {

// One conjugate-gradient solver per bin over the operator as a PETSc shell matrix, with
// the Jacobi preconditioner from its diagonal. Bins are solved one after the other:
// PETSc is not thread-safe, and one CG over all bins at once (measured) takes as many
// iterations as the slowest bin, 1.5x the operator work of the bins' own (ordinate-bench's
// deck: 52 x 8 applications instead of 275). The vertex form is singular in 2D and 3D
// (the hourglass modes have no mean and no face-mean gradient), but the right-hand side
// lies in its range and the prolongation drops that null space, so CG stays consistent.
struct DiffusionOperator::KrylovSolver {
  struct Bin {
    const DiffusionOperator* op = nullptr;
    std::size_t bin = 0;
    linear::ShellCg cg;
  };
  std::vector<Bin> bins;
  Vec rhs = nullptr, solution = nullptr;
  static constexpr const char* kSolve = "diffusion solve";

  static void check(PetscErrorCode code, const char* call) { linear::check(code, call, kSolve); }
  static PetscErrorCode multiply(Mat A, Vec in, Vec out) {
    void* raw = nullptr;
    PetscCall(MatShellGetContext(A, &raw));
    const auto* b = static_cast<const Bin*>(raw);
    return linear::with_arrays(in, out,
                               [b](const double* x, double* y) { b->op->apply(b->bin, x, y); });
  }
  static PetscErrorCode diagonal(Mat A, Vec d) {
    void* raw = nullptr;
    PetscCall(MatShellGetContext(A, &raw));
    const auto* b = static_cast<const Bin*>(raw);
    PetscScalar* v = nullptr;
    PetscCall(VecGetArray(d, &v));
    const std::size_t n = b->op->unknowns_;
    std::copy_n(b->op->diagonal_of(b->bin), n, v);
    PetscCall(VecRestoreArray(d, &v));
    return 0;
  }

  explicit KrylovSolver(const DiffusionOperator& op) : bins(op.bins_) {
    linear::ensure_petsc();
    const auto n = static_cast<PetscInt>(op.unknowns_);
    for (std::size_t g = 0; g < bins.size(); ++g) {
      Bin& b = bins[g];
      b.op = &op;
      b.bin = g;
      b.cg = linear::make_shell_cg(PETSC_COMM_SELF, n, n, &b, multiply, diagonal, "diffusion_",
                                   kSolve);
    }
    check(VecCreateSeqWithArray(PETSC_COMM_SELF, 1, n, nullptr, &rhs), "VecCreateSeqWithArray");
    check(VecCreateSeqWithArray(PETSC_COMM_SELF, 1, n, nullptr, &solution),
          "VecCreateSeqWithArray");
  }
  ~KrylovSolver() {
    if (!linear::petsc_running()) return;  // finalized at exit already: nothing left to free
    VecDestroy(&solution);
    VecDestroy(&rhs);
    for (Bin& b : bins) linear::destroy(b.cg);
  }
  KrylovSolver(const KrylovSolver&) = delete;
  KrylovSolver& operator=(const KrylovSolver&) = delete;

  int solve(std::size_t g, const double* b, double* e, double tolerance) {
    check(VecPlaceArray(rhs, b), "VecPlaceArray");
    check(VecPlaceArray(solution, e), "VecPlaceArray");
    int iterations = 0;
    try {
      iterations = linear::solve_shell_cg(bins[g].cg, rhs, solution, tolerance, kSolve);
    } catch (...) {
      VecResetArray(solution);
      VecResetArray(rhs);
      throw;
    }
    VecResetArray(solution);
    VecResetArray(rhs);
    return iterations;
  }
};

DiffusionSolver::~DiffusionSolver() = default;
DiffusionOperator::~DiffusionOperator() = default;

DiffusionCoefficients DiffusionCoefficients::of(const MaterialFields& m,
                                                const std::vector<double>* extra_removal,
                                                double extent) {
  const double sigma_floor = 1.0 / (3.0 * extent);
  DiffusionCoefficients k;
  k.bins = m.bins;
  const std::size_t n = m.bins * m.cells;
  k.removal.resize(n);
  k.diffusion.resize(n);
  for (std::size_t g = 0; g < m.bins; ++g)
    for (std::size_t c = 0; c < m.cells; ++c) {
      const std::size_t gc = g * m.cells + c;
      k.removal[gc] = m.sigma_a[gc] + (extra_removal ? (*extra_removal)[gc] : 0.0);
      const double sigma_tr = k.removal[gc] + m.sigma_s[gc] * (1.0 - m.hg_g[c]);
      k.diffusion[gc] = 1.0 / (3.0 * std::max(sigma_tr, sigma_floor));
    }
  return k;
}

std::unique_ptr<DiffusionOperator> DiffusionOperator::make(
    SpatialScheme scheme, const mesh::StructuredGrid& grid, const MaterialFields& materials,
    const std::array<BoundarySpec, 6>& boundaries, const std::vector<double>* extra_removal) {
  double extent = 0.0;
  for (int a = 0; a < grid.dimension(); ++a)
    extent = std::max(extent, grid.upper(a) - grid.lower(a));
  return make(scheme, grid, DiffusionCoefficients::of(materials, extra_removal, extent),
              boundaries);
}

std::unique_ptr<DiffusionOperator> DiffusionOperator::make(
    SpatialScheme scheme, const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
    const std::array<BoundarySpec, 6>& boundaries) {
  return scheme == SpatialScheme::diamond
             ? make_vertex_diffusion(grid, std::move(coefficients), boundaries)
             : make_upwind_diffusion(grid, std::move(coefficients), boundaries);
}

DiffusionOperator::DiffusionOperator(const mesh::StructuredGrid& grid, DiffusionCoefficients k,
                                     const std::array<BoundarySpec, 6>& boundaries)
    : grid_(grid),
      cells_(grid.cell_count()),
      bins_(k.bins),
      removal_(std::move(k.removal)),
      diffusion_(std::move(k.diffusion)) {
  for (int a = 0; a < 3; ++a)
    periodic_[a] = a < grid.dimension() && boundaries[2 * a].kind == FaceKind::periodic;
  for (int f = 0; f < 6; ++f)
    reflective_[f] = f < 2 * grid.dimension() && boundaries[f].kind == FaceKind::reflective;
}

void DiffusionOperator::finish(std::size_t unknowns, int half_bandwidth) {
  unknowns_ = unknowns;
  diagonal_.resize(bins_ * unknowns_);
  for (std::size_t g = 0; g < bins_; ++g) diagonal(g, diagonal_.data() + g * unknowns_);
  if (grid_.dimension() != 1 || periodic_[0]) return;  // conjugate gradients
  // 1D: the band read off by probing with every (2k+1)-th unknown set (no two of them
  // share a row of the band), then LU-factored once; Jacobi-CG would need O(n)
  // iterations per solve.
  half_bandwidth_ = half_bandwidth;
  const std::size_t k = static_cast<std::size_t>(half_bandwidth), w = 2 * k + 1, nu = unknowns_;
  band_.assign(bins_ * nu * w, 0.0);
  std::vector<double> x(nu), y(nu);
  for (std::size_t g = 0; g < bins_; ++g) {
    double* band = band_.data() + g * nu * w;
    for (std::size_t s = 0; s < w; ++s) {
      for (std::size_t j = 0; j < nu; ++j) x[j] = j % w == s ? 1.0 : 0.0;
      apply(g, x.data(), y.data());
      for (std::size_t i = 0; i < nu; ++i) {
        // The column of colour s within the band of row i.
        const std::size_t first = i >= k ? i - k : 0;
        std::size_t j = first + (s + w - first % w) % w;
        if (j < nu && j <= i + k) band[i * w + (j + k - i)] = y[i];
      }
    }
    for (std::size_t i = 0; i < nu; ++i)  // Gaussian elimination: SPD, no pivoting
      for (std::size_t r = i + 1; r < std::min(nu, i + k + 1); ++r) {
        const double l = band[r * w + (i + k - r)] / band[i * w + k];
        band[r * w + (i + k - r)] = l;
        for (std::size_t c = i + 1; c < std::min(nu, i + k + 1); ++c)
          band[r * w + (c + k - r)] -= l * band[i * w + (c + k - i)];
      }
  }
}

void DiffusionOperator::banded_solve(std::size_t bin, double* x) const {
  const std::size_t k = static_cast<std::size_t>(half_bandwidth_), w = 2 * k + 1, nu = unknowns_;
  const double* band = band_.data() + bin * nu * w;
  for (std::size_t r = 0; r < nu; ++r)
    for (std::size_t i = r >= k ? r - k : 0; i < r; ++i) x[r] -= band[r * w + (i + k - r)] * x[i];
  for (std::size_t i = nu; i-- > 0;) {
    for (std::size_t c = i + 1; c < std::min(nu, i + k + 1); ++c)
      x[i] -= band[i * w + (c + k - i)] * x[c];
    x[i] /= band[i * w + k];
  }
}

int DiffusionOperator::solve(const double* cell_rhs, double* cell_e, double tolerance) const {
  const std::size_t n = unknowns_;
  std::vector<double> rhs(bins_ * n), e(bins_ * n, 0.0);
  for (std::size_t g = 0; g < bins_; ++g) restrict_rhs(cell_rhs + g * cells_, rhs.data() + g * n);
  int iterations = 0;
  if (half_bandwidth_ > 0) {
    e = rhs;
    for (std::size_t g = 0; g < bins_; ++g) banded_solve(g, e.data() + g * n);
    iterations = static_cast<int>(bins_);
  } else {
    if (!krylov_) krylov_ = std::make_unique<KrylovSolver>(*this);
    for (std::size_t g = 0; g < bins_; ++g)
      iterations += krylov_->solve(g, rhs.data() + g * n, e.data() + g * n, tolerance);
  }
  for (std::size_t g = 0; g < bins_; ++g) prolong(e.data() + g * n, cell_e + g * cells_);
  return iterations;
}

}  // namespace ordinate
