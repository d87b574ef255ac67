#pragma once
// Upwind sweep of one batch of ordinates that share a sweep direction (an octant in 3D,
// a quadrant in 2D, a half-range in 1D) through one block of cells.
//
// Discrete relation (per cell, per ordinate, bin-integrated radiance psi):
//   sum_a |omega_a| / d_a (psi_out,a - psi_in,a) + sigma_t psi = q
// closed by psi_out = psi (step) or psi_out = 2 psi - psi_in (diamond, with the
// set-to-zero fixup for negative outflow). The block knows nothing global: it takes its
// inflow faces and returns its outflow faces in the same arrays, so that a domain
// decomposition (KBA pipelining) can hand faces between blocks.
//
// Layout, and why it is fastest: the ordinates of a batch are the innermost index of
// every face array, coefficient and basis the kernel reads ([face cell][lane],
// [term][lane]). All lanes visit the cells in the same order, so the cell-to-cell
// recurrence along x runs on independent SIMD lanes instead of one latency-bound chain,
// the per-cell data (sigma_t, the moment source) is loaded once for the whole batch,
// and each cell's moments are one short reduction over lanes.

#include <cstddef>

#include "solver/core/scene.hpp"

namespace ordinate::sweep {

/// Lanes of one SIMD register of doubles on the target the build is for: a batch's lane
/// count is a multiple of it, so the lane loops have no remainder. ORDINATE_LANE_WIDTH
/// overrides it (a measurement: 4 lanes on the 2-core AMD machines run as fast as 8).
#if defined(ORDINATE_LANE_WIDTH)
inline constexpr int kLaneWidth = ORDINATE_LANE_WIDTH;
#elif defined(__AVX512F__)
inline constexpr int kLaneWidth = 8;
#elif defined(__AVX__)
inline constexpr int kLaneWidth = 4;
#else
inline constexpr int kLaneWidth = 2;
#endif


/// A block of nx x ny x nz cells, x fastest, with uniform spacing.
struct Block {
  std::size_t nx, ny, nz;
  double dx, dy, dz;
};

/// A graded index seen by one ordinate's sweep. Face values of the radiance are
/// reconstructed in the basic radiance L / eta^2 (eta^2 at the face times the upwind
/// cell's L / eta^2), and the angular redistribution out of this ordinate is a removal;
/// its inflow from neighbouring directions arrives in `angular_source`. With the
/// angular fluxes built from the same eta^2 face values, L = eta^2 B is kept exactly.
struct RefractiveCells {
  const double* eta2_cell;     // [cell]
  const double* eta2_face[3];  // per axis, faces x-fastest: x [nz][ny][nx+1], y [nz][ny+1][nx], z [nz+1][ny][nx]
  const double* angular_removal;  // [cell] outflow of this ordinate through its (mu, phi) faces
};

/// Everything one batch's sweep reads and writes; `lanes` ordinates, all travelling in
/// the direction `positive` (per axis). The source of lane l at a cell is
/// sum_s source[cell * source_terms + s] * source_basis[s * lanes + l];
/// moments[cell * moment_terms + k] += sum_l moment_basis[k * lanes + l] psi_l.
struct BatchSweep {
  int lanes = 0;  // a multiple of kLaneWidth
  bool positive[3] = {true, true, true};
  const double* coefficient[3] = {nullptr, nullptr, nullptr};  // [lane] |omega_a| / d_a
  const double* sigma_t = nullptr;                // [cell], shared by the lanes
  const double* const* sigma_t_of = nullptr;      // [lane] -> [cell]: per-ordinate sigma_t, or null
  const double* source = nullptr;                 // [cell][source_terms]
  const double* source_basis = nullptr;           // [source_terms][lane]
  int source_terms = 1;
  const double* const* angular_source = nullptr;  // [lane] -> [cell] the ordinate's own source, or null
  double* moments = nullptr;                      // [cell][moment_terms]
  const double* moment_basis = nullptr;           // [moment_terms][lane]
  int moment_terms = 1;
  double* const* angular_flux = nullptr;          // [lane] -> [cell] psi written back, or null
  double* x_face = nullptr;  // [nz * ny][lanes]: inflow on entry, outflow on return
  double* y_face = nullptr;  // [nz * nx][lanes]
  double* z_face = nullptr;  // [ny * nx][lanes]
  double* scratch = nullptr; // 8 * lanes doubles, owned by the calling thread
};

/// Counts what the sweep had to repair.
struct SweepCounters {
  std::size_t negative_fixups = 0;
};

/// Whether diamond repairs negative outflow. The repair makes the sweep nonlinear, so
/// the Krylov operator (applied to vectors of any sign) sweeps without it.
enum class Fixup { on, off };

/// Dispatches to a kernel specialised for the dimension, the scheme and the common term
/// counts (1 and 10 moments, isotropic source), so the lane loop has no branch on what
/// the scene leaves out.
SweepCounters sweep_batch(const Block& block, const BatchSweep& batch, int dimension, SpatialScheme scheme,
                          Fixup fixup = Fixup::on);

/// The graded-index sweep of one ordinate (refraction set, angular_source required):
/// the relation above in L / eta^2 with the angular outflow as removal.
struct OrdinateSweep {
  double coefficient[3];  // |omega_a| / d_a
  bool positive[3];
  const double* sigma_t;
  const double* source;
  const double* source_basis;  // [source_terms] of this ordinate
  int source_terms;
  const double* angular_source;  // [cell]
  double* moments;
  double* angular_flux;  // [cell] or null
  const double* moment_basis;  // [moment_terms] of this ordinate
  int moment_terms;
  double* x_face;  // [nz * ny]
  double* y_face;  // [nz * nx]
  double* z_face;  // [ny * nx]
  const RefractiveCells* refraction;
};
SweepCounters sweep_block_refractive(const Block& block, const OrdinateSweep& sweep, int dimension,
                                     SpatialScheme scheme, Fixup fixup = Fixup::on);

}  // namespace ordinate::sweep
