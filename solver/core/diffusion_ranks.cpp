#include "solver/core/diffusion_ranks.hpp"

#include <petscdmda.h>
#include <petscksp.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/petsc_util.hpp"
#include "solver/linear/shell_cg.hpp"

namespace ordinate {
namespace {

constexpr const char* kSolve = "diffusion solve across ranks";
void check(PetscErrorCode code, const char* call) { linear::check(code, call, kSolve); }

/// A box of the global index space (cells or vertices), x fastest: the layout of a
/// block's arrays and of PETSc's DMDA vectors alike.
/// A periodic axis split across ranks reaches past the domain's ends (negative first).
struct Box {
  std::array<std::ptrdiff_t, 3> first{0, 0, 0};
  std::array<std::size_t, 3> count{1, 1, 1};
  std::size_t size() const { return count[0] * count[1] * count[2]; }
  std::ptrdiff_t end(int a) const { return first[a] + static_cast<std::ptrdiff_t>(count[a]); }
  std::size_t at(std::ptrdiff_t i, std::ptrdiff_t j, std::ptrdiff_t k) const {
    const auto nx = static_cast<std::ptrdiff_t>(count[0]),
               ny = static_cast<std::ptrdiff_t>(count[1]);
    return static_cast<std::size_t>(((k - first[2]) * ny + (j - first[1])) * nx + (i - first[0]));
  }
  bool contains(const Box& b) const {
    for (int a = 0; a < 3; ++a)
      if (b.first[a] < first[a] || b.end(a) > end(a)) return false;
    return true;
  }
};

/// dst (laid out as `to`) takes src (laid out as `from`) over `region`, inside both.
void copy_box(const double* src, const Box& from, double* dst, const Box& to, const Box& region) {
  for (std::ptrdiff_t k = region.first[2]; k < region.end(2); ++k)
    for (std::ptrdiff_t j = region.first[1]; j < region.end(1); ++j)
      std::copy_n(src + from.at(region.first[0], j, k), region.count[0],
                  dst + to.at(region.first[0], j, k));
}

class BlockDiffusion final : public DiffusionSolver {
 public:
  BlockDiffusion(SpatialScheme scheme, const mesh::StructuredGrid& grid,
                 const MaterialFields& materials, const std::array<BoundarySpec, 6>& boundaries,
                 const std::vector<double>* extra_removal, const RankFaces& ranks);
  ~BlockDiffusion() override;
  BlockDiffusion(const BlockDiffusion&) = delete;
  BlockDiffusion& operator=(const BlockDiffusion&) = delete;
  int solve(const double* rhs, double* e, double tolerance) const override;

 private:
  /// The DMDA of the unknowns (the cells, or the vertices), its vectors, and each bin's
  /// conjugate-gradient solver.
  void build_unknowns(bool vertices, const std::array<std::size_t, 3>& domain,
                      const std::array<std::vector<std::size_t>, 3>& split, const RankFaces& ranks);
  struct Bin {
    const BlockDiffusion* self = nullptr;
    std::size_t bin = 0;
    linear::ShellCg cg;
  };
  /// A DMDA over `sizes` split as `split` (the counts of each rank row per axis).
  DM make_dm(const std::array<std::size_t, 3>& sizes,
             const std::array<std::vector<std::size_t>, 3>& split, int stencil) const;
  static std::pair<Box, Box> corners(DM dm);
  /// The ghosted values of `dm` (its ghost box) from the values this rank owns (null:
  /// those already in `global`).
  void fill_ghosts(DM dm, Vec global, Vec local, const double* owned,
                   std::vector<double>& ghosted) const;
  static PetscErrorCode multiply(Mat A, Vec in, Vec out);
  static PetscErrorCode diagonal(Mat A, Vec d);

  int dimension_;
  std::size_t bins_;
  std::array<bool, 3> wraps_{false, false,
                             false};  // periodic axes split across ranks: the DMDA's ghosts wrap
  Box block_, grown_;                 // this rank's cells; grown by the operator's reach
  Box owned_, grown_unknowns_,
      ghosts_;  // unknowns: this rank's, the grown block's, the DMDA's ghosted
  std::unique_ptr<mesh::StructuredGrid> grown_grid_;
  std::unique_ptr<DiffusionOperator> op_;    // on the grown block
  DM cells_ = nullptr, unknowns_ = nullptr;  // unknowns_ == cells_ for the cell form
  Vec cell_global_ = nullptr, cell_local_ = nullptr, rhs_ = nullptr, solution_ = nullptr,
      local_ = nullptr;
  std::vector<Bin> solvers_;
  mutable std::vector<double> grown_cells_, grown_values_, ghost_values_, grown_product_;
};

DM BlockDiffusion::make_dm(const std::array<std::size_t, 3>& sizes,
                           const std::array<std::vector<std::size_t>, 3>& split,
                           int stencil) const {
  std::array<std::vector<PetscInt>, 3> own;
  for (int a = 0; a < 3; ++a) own[a].assign(split[a].begin(), split[a].end());
  const auto n = [&](int a) { return static_cast<PetscInt>(sizes[a]); };
  const auto p = [&](int a) { return static_cast<PetscInt>(own[a].size()); };
  const auto kind = [&](int a) { return wraps_[a] ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE; };
  DM dm = nullptr;
  if (dimension_ == 1)
    check(DMDACreate1d(PETSC_COMM_WORLD, kind(0), n(0), 1, stencil, own[0].data(), &dm),
          "DMDACreate1d");
  else if (dimension_ == 2)
    check(DMDACreate2d(PETSC_COMM_WORLD, kind(0), kind(1), DMDA_STENCIL_BOX, n(0), n(1), p(0), p(1),
                       1, stencil, own[0].data(), own[1].data(), &dm),
          "DMDACreate2d");
  else
    check(DMDACreate3d(PETSC_COMM_WORLD, kind(0), kind(1), kind(2), DMDA_STENCIL_BOX, n(0), n(1),
                       n(2), p(0), p(1), p(2), 1, stencil, own[0].data(), own[1].data(),
                       own[2].data(), &dm),
          "DMDACreate3d");
  check(DMSetUp(dm), "DMSetUp");
  return dm;
}

std::pair<Box, Box> BlockDiffusion::corners(DM dm) {
  PetscInt f[3] = {0, 0, 0}, c[3] = {1, 1, 1}, gf[3] = {0, 0, 0}, gc[3] = {1, 1, 1};
  check(DMDAGetCorners(dm, &f[0], &f[1], &f[2], &c[0], &c[1], &c[2]), "DMDAGetCorners");
  check(DMDAGetGhostCorners(dm, &gf[0], &gf[1], &gf[2], &gc[0], &gc[1], &gc[2]),
        "DMDAGetGhostCorners");
  Box owned, ghosted;
  for (int a = 0; a < 3; ++a) {
    owned.first[a] = f[a], owned.count[a] = static_cast<std::size_t>(std::max<PetscInt>(c[a], 1));
    ghosted.first[a] = gf[a],
    ghosted.count[a] = static_cast<std::size_t>(std::max<PetscInt>(gc[a], 1));
  }
  return {owned, ghosted};
}

BlockDiffusion::BlockDiffusion(SpatialScheme scheme, const mesh::StructuredGrid& grid,
                               const MaterialFields& materials,
                               const std::array<BoundarySpec, 6>& boundaries,
                               const std::vector<double>* extra_removal, const RankFaces& ranks)
    : dimension_(grid.dimension()), bins_(materials.bins) {
  linear::ensure_petsc();
  const bool vertices = scheme == SpatialScheme::diamond;
  const std::size_t reach = vertices ? 1 : 2;  // cells beyond the block that an owned row reads
  std::array<std::size_t, 3> domain{1, 1, 1};
  std::array<std::vector<std::size_t>, 3> split;
  for (int a = 0; a < 3; ++a) {
    split[a] = a < dimension_ ? ranks.cells_per_rank[a] : std::vector<std::size_t>{1};
    domain[a] = 0;
    for (std::size_t n : split[a]) domain[a] += n;
    const auto place = static_cast<std::size_t>(ranks.coordinate[a]);
    for (std::size_t q = 0; q < place; ++q)
      block_.first[a] += static_cast<std::ptrdiff_t>(split[a][q]);
    block_.count[a] = split[a][place];
    wraps_[a] = a < dimension_ && ranks.periodic[a] && split[a].size() > 1;
    if (a < dimension_ && split[a].size() > 1 &&
        *std::min_element(split[a].begin(), split[a].end()) < 2)
      throw std::invalid_argument(
          "DSA across ranks needs at least 2 cells per rank along every split axis");
  }
  // The grown block and its grid (the block's spacing, extended by whole cells).
  std::array<double, 3> lower{}, upper{};
  for (int a = 0; a < 3; ++a) {
    const auto r = static_cast<std::ptrdiff_t>(a < dimension_ ? reach : 0),
               n = static_cast<std::ptrdiff_t>(domain[a]);
    // Clipped at the domain's ends, except around a periodic axis, where they wrap.
    grown_.first[a] =
        wraps_[a] ? block_.first[a] - r : std::max<std::ptrdiff_t>(block_.first[a] - r, 0);
    grown_.count[a] = static_cast<std::size_t>(
        (wraps_[a] ? block_.end(a) + r : std::min(n, block_.end(a) + r)) - grown_.first[a]);
    const double h = grid.spacing(a);
    lower[a] = a < dimension_
                   ? grid.lower(a) - h * static_cast<double>(block_.first[a] - grown_.first[a])
                   : grid.lower(a);
    upper[a] = a < dimension_ ? lower[a] + h * static_cast<double>(grown_.count[a]) : grid.upper(a);
  }
  grown_grid_ = std::make_unique<mesh::StructuredGrid>(dimension_, grown_.count, lower, upper);

  // The cells' DMDA, its ghosts exactly the grown block; the block's coefficients (D
  // capped at the whole domain's extent, as the serial operator does) grown through it.
  cells_ = make_dm(domain, split, static_cast<int>(reach));
  const auto [cell_owned, cell_ghosts] = corners(cells_);
  for (int a = 0; a < 3; ++a)
    if (cell_owned.first[a] != block_.first[a] || cell_owned.count[a] != block_.count[a] ||
        cell_ghosts.first[a] != grown_.first[a] || cell_ghosts.count[a] != grown_.count[a])
      throw std::logic_error("the DMDA's blocks differ from the transport's decomposition");
  check(DMCreateGlobalVector(cells_, &cell_global_), "DMCreateGlobalVector");
  check(DMCreateLocalVector(cells_, &cell_local_), "DMCreateLocalVector");
  DiffusionCoefficients own = DiffusionCoefficients::of(materials, extra_removal,
                                                        ranks.domain_extent),
                        grown;
  grown.bins = bins_;
  const std::size_t nc = block_.size(), ng = grown_.size();
  grown.removal.resize(bins_ * ng);
  grown.diffusion.resize(bins_ * ng);
  for (std::size_t g = 0; g < bins_; ++g) {
    fill_ghosts(cells_, cell_global_, cell_local_, own.removal.data() + g * nc, grown_cells_);
    std::copy(grown_cells_.begin(), grown_cells_.end(),
              grown.removal.begin() + static_cast<std::ptrdiff_t>(g * ng));
    fill_ghosts(cells_, cell_global_, cell_local_, own.diffusion.data() + g * nc, grown_cells_);
    std::copy(grown_cells_.begin(), grown_cells_.end(),
              grown.diffusion.begin() + static_cast<std::ptrdiff_t>(g * ng));
  }
  // Faces across ranks are vacuum in `boundaries`: the grown block's outer layer is read
  // by no owned row, so its boundary terms there do not matter; so are the ends of a
  // split periodic axis (the DMDA's ghosts wrap it).
  std::array<BoundarySpec, 6> grown_faces = boundaries;
  for (int a = 0; a < dimension_; ++a)
    if (wraps_[a])
      grown_faces[static_cast<std::size_t>(2 * a)] =
          grown_faces[static_cast<std::size_t>(2 * a + 1)] = BoundarySpec{};
  op_ = DiffusionOperator::make(scheme, *grown_grid_, std::move(grown), grown_faces);

  build_unknowns(vertices, domain, split, ranks);
}

void BlockDiffusion::build_unknowns(bool vertices, const std::array<std::size_t, 3>& domain,
                                    const std::array<std::vector<std::size_t>, 3>& split,
                                    const RankFaces& ranks) {
  // The unknowns: the cells, or the vertices (each rank row owns its block's low layer,
  // the last row the high one too; a periodic axis has as many vertices as cells, and
  // the grown block one more than its cells unless it holds the whole periodic axis).
  if (vertices) {
    std::array<std::size_t, 3> sizes = domain;
    std::array<std::vector<std::size_t>, 3> vertex_split = split;
    grown_unknowns_ = grown_;
    for (int a = 0; a < dimension_; ++a) {
      if (!ranks.periodic[a]) ++sizes[a], ++vertex_split[a].back();
      if (!ranks.periodic[a] || wraps_[a]) ++grown_unknowns_.count[a];
    }
    unknowns_ = make_dm(sizes, vertex_split, 2);
  } else {
    check(PetscObjectReference(reinterpret_cast<PetscObject>(cells_)), "PetscObjectReference");
    unknowns_ = cells_;
    grown_unknowns_ = grown_;
  }
  std::tie(owned_, ghosts_) = corners(unknowns_);
  if (!ghosts_.contains(grown_unknowns_) || !grown_unknowns_.contains(owned_))
    throw std::logic_error("the unknowns' ghosts do not cover the grown block");
  check(DMCreateGlobalVector(unknowns_, &rhs_), "DMCreateGlobalVector");
  check(VecDuplicate(rhs_, &solution_), "VecDuplicate");
  check(DMCreateLocalVector(unknowns_, &local_), "DMCreateLocalVector");
  grown_values_.assign(grown_unknowns_.size(), 0.0);
  grown_product_.assign(grown_unknowns_.size(), 0.0);

  PetscInt global = 0;
  check(VecGetSize(rhs_, &global), "VecGetSize");
  const auto local = static_cast<PetscInt>(owned_.size());
  solvers_.resize(bins_);
  for (std::size_t g = 0; g < bins_; ++g) {
    Bin& b = solvers_[g];
    b.self = this;
    b.bin = g;
    b.cg = linear::make_shell_cg(PETSC_COMM_WORLD, local, global, &b, multiply, diagonal,
                                 "diffusion_", kSolve);
  }
}

BlockDiffusion::~BlockDiffusion() {
  if (!linear::petsc_running()) return;  // finalized at exit already: nothing left to free
  for (Bin& b : solvers_) linear::destroy(b.cg);
  VecDestroy(&local_);
  VecDestroy(&solution_);
  VecDestroy(&rhs_);
  VecDestroy(&cell_local_);
  VecDestroy(&cell_global_);
  DMDestroy(&unknowns_);
  DMDestroy(&cells_);
}

void BlockDiffusion::fill_ghosts(DM dm, Vec global, Vec local, const double* owned,
                                 std::vector<double>& ghosted) const {
  PetscInt n = 0;
  if (owned) {
    PetscScalar* g = nullptr;
    check(VecGetLocalSize(global, &n), "VecGetLocalSize");
    check(VecGetArray(global, &g), "VecGetArray");
    std::copy_n(owned, n, g);
    check(VecRestoreArray(global, &g), "VecRestoreArray");
  }
  check(DMGlobalToLocalBegin(dm, global, INSERT_VALUES, local), "DMGlobalToLocalBegin");
  check(DMGlobalToLocalEnd(dm, global, INSERT_VALUES, local), "DMGlobalToLocalEnd");
  const PetscScalar* l = nullptr;
  check(VecGetLocalSize(local, &n), "VecGetLocalSize");
  check(VecGetArrayRead(local, &l), "VecGetArrayRead");
  ghosted.assign(l, l + n);
  check(VecRestoreArrayRead(local, &l), "VecRestoreArrayRead");
}

PetscErrorCode BlockDiffusion::multiply(Mat A, Vec in, Vec out) {
  void* raw = nullptr;
  PetscCall(MatShellGetContext(A, &raw));
  const auto* b = static_cast<const Bin*>(raw);
  const BlockDiffusion& s = *b->self;
  // The iterate's ghosts, the grown block's product, its owned rows.
  PetscCall(DMGlobalToLocalBegin(s.unknowns_, in, INSERT_VALUES, s.local_));
  PetscCall(DMGlobalToLocalEnd(s.unknowns_, in, INSERT_VALUES, s.local_));
  const PetscScalar* l = nullptr;
  PetscCall(VecGetArrayRead(s.local_, &l));
  copy_box(l, s.ghosts_, s.grown_values_.data(), s.grown_unknowns_, s.grown_unknowns_);
  PetscCall(VecRestoreArrayRead(s.local_, &l));
  s.op_->apply(b->bin, s.grown_values_.data(), s.grown_product_.data());
  PetscScalar* y = nullptr;
  PetscCall(VecGetArray(out, &y));
  copy_box(s.grown_product_.data(), s.grown_unknowns_, y, s.owned_, s.owned_);
  PetscCall(VecRestoreArray(out, &y));
  return 0;
}

PetscErrorCode BlockDiffusion::diagonal(Mat A, Vec d) {
  void* raw = nullptr;
  PetscCall(MatShellGetContext(A, &raw));
  const auto* b = static_cast<const Bin*>(raw);
  const BlockDiffusion& s = *b->self;
  PetscScalar* v = nullptr;
  PetscCall(VecGetArray(d, &v));
  copy_box(s.op_->diagonal_of(b->bin), s.grown_unknowns_, v, s.owned_, s.owned_);
  PetscCall(VecRestoreArray(d, &v));
  return 0;
}

int BlockDiffusion::solve(const double* rhs, double* e, double tolerance) const {
  const std::size_t nc = block_.size();
  int iterations = 0;
  for (std::size_t g = 0; g < bins_; ++g) {
    // Right-hand side: the grown block's cells, restricted to its unknowns, owned ones kept.
    fill_ghosts(cells_, cell_global_, cell_local_, rhs + g * nc, grown_cells_);
    op_->restrict_rhs(grown_cells_.data(), grown_values_.data());
    PetscScalar* b = nullptr;
    check(VecGetArray(rhs_, &b), "VecGetArray");
    copy_box(grown_values_.data(), grown_unknowns_, b, owned_, owned_);
    check(VecRestoreArray(rhs_, &b), "VecRestoreArray");
    iterations += linear::solve_shell_cg(solvers_[g].cg, rhs_, solution_, tolerance, kSolve);
    // The solution's ghosts, prolonged to the grown block's cells, this block's kept.
    fill_ghosts(unknowns_, solution_, local_, nullptr, ghost_values_);
    copy_box(ghost_values_.data(), ghosts_, grown_values_.data(), grown_unknowns_, grown_unknowns_);
    op_->prolong(grown_values_.data(), grown_cells_.data());
    copy_box(grown_cells_.data(), grown_, e + g * nc, block_, block_);
  }
  return iterations;
}

}  // namespace

std::unique_ptr<DiffusionSolver> make_block_diffusion(SpatialScheme scheme,
                                                      const mesh::StructuredGrid& grid,
                                                      const MaterialFields& materials,
                                                      const std::array<BoundarySpec, 6>& boundaries,
                                                      const std::vector<double>* extra_removal,
                                                      const RankFaces& ranks) {
  return std::make_unique<BlockDiffusion>(scheme, grid, materials, boundaries, extra_removal,
                                          ranks);
}

}  // namespace ordinate
