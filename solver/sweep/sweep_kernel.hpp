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
#include <cstdint>
#include <vector>

#include "solver/problem/scene.hpp"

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

/// Everything one batch's sweep reads and writes; `lanes` ordinates, all travelling in
/// the direction `positive` (per axis). The source of lane l at a cell is
/// sum_s source[cell * source_terms + s] * source_basis[s * lanes + l];
/// moments[cell * moment_terms + k] += sum_l moment_basis[k * lanes + l] psi_l.
/// Cells along x whose harmonic sources and moments the sweep computes together (each
/// basis register it loads feeds every one of them), and the kernels' scratch per lane:
/// four lane factors, then a source and a psi per grouped cell.
inline constexpr int kHarmonicGroup = 8;
/// Doubles between one cell's lanes and the next's in the row buffers beyond the lanes.
inline constexpr int kRowBufferPad = 8;
inline constexpr int kScratchPerLane = 4 + 2 * kHarmonicGroup;

struct BatchSweep {
  int lanes = 0;       // a multiple of kLaneWidth
  int real_lanes = 0;  // lanes before the padding (0: all)
  bool positive[3] = {true, true, true};
  const double* coefficient[3] = {nullptr, nullptr, nullptr};  // [lane] |omega_a| / d_a
  const double* sigma_t = nullptr;                             // [cell], shared by the lanes
  const double* const* sigma_t_of = nullptr;  // [lane] -> [cell]: per-ordinate sigma_t, or null
  const double* source = nullptr;             // [cell][source_terms]
  const double* source_basis = nullptr;       // [source_terms][lane]
  int source_terms = 1;
  const double* const* angular_source =
      nullptr;                           // [lane] -> [cell] the ordinate's own source, or null
  double* moments = nullptr;             // [cell][moment_terms]
  const double* moment_basis = nullptr;  // [moment_terms][lane]
  int moment_terms = 1;
  /// Optional, for many moment terms: the basis as [lane][padded terms]
  /// (SweepBatch::by_term); the kernel then accumulates registers of terms.
  const double* moment_basis_by_term = nullptr;
  double* const* angular_flux = nullptr;  // [lane] -> [cell] psi written back, or null
  /// With per-lane rows (angular_source, angular_flux): [nx][lanes + kRowBufferPad]
  /// scratch each, owned by the calling thread, through which the kernel reads and
  /// writes them a row at a time.
  double* row_source = nullptr;
  double* row_sigma = nullptr;
  double* row_flux = nullptr;
  double* x_face = nullptr;   // [nz * ny][lanes]: inflow on entry, outflow on return
  double* y_face = nullptr;   // [nz * nx][lanes]
  double* z_face = nullptr;   // [ny * nx][lanes]
  double* scratch = nullptr;  // kScratchPerLane * lanes doubles, owned by the calling thread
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
SweepCounters sweep_batch(const Block& block, const BatchSweep& batch, int dimension,
                          SpatialScheme scheme, Fixup fixup = Fixup::on);

/// The direction faces between the lanes of a batch, seen from their receiving lanes
/// ([face slot][lane]: the faces into lane l are s lanes + l for its kOutflowFaces slots,
/// a slot without a face inside the batch with k = 0), as arrays over faces so
/// that one cell's coefficients are one vector loop: face e brings
/// max(0, k_e . g) psi_from[e] per unit solid angle, g = grad ln eta of the cell in the
/// quadrature's frame, k_e the face's flux integral signed toward the receiving lane and
/// divided by its weight.
/// Direction faces of one ordinate of a product quadrature: two in phi, two in mu.
inline constexpr int kOutflowFaces = 4;

struct LaneCouplings {
  const int* from = nullptr;                         // [face] the sending lane
  const double* k[3] = {nullptr, nullptr, nullptr};  // [face] per component
  int faces = 0;
};

/// A batch through a graded index. The relation of the plain sweep in L / eta^2 with
/// the angular outflow as a removal,
///   sum_a |w_a|/h_a (eta2_out,a Lt_out,a - L_in,a) + (sigma_t + r_ang) L = q + inflow,
/// closed by Lt_out = L / eta2_c (step) or Lt_out = 2 L / eta2_c - L_in / eta2_in
/// (diamond). Each cell solves its lanes in increasing omega . g: the angular velocity
/// is the tangential part of g, so directions flow toward g and that order is upwind;
/// inflow from lanes already solved in this cell is taken fresh (Gauss-Seidel), the rest
/// (faces leaving the batch, or against the order) from the previous sweep, in `inflow`.
/// The order of every cell is sorted once per solve (upwind_orders), not per sweep.
/// Everything but that ordered solve runs across lanes (or faces) in vector loops; the
/// ordered solve multiplies by each lane's precomputed reciprocal, so its chain of
/// dependent lanes carries no division.
struct RefractiveBatch {
  int lanes = 0;  // real lanes only: this kernel runs lane by lane
  bool positive[3] = {true, true, true};
  const double* coefficient[3] = {nullptr, nullptr, nullptr};  // [lane] |omega_a| / d_a
  const double* const* sigma_t_of = nullptr;                   // [lane] -> [cell]
  const double* source = nullptr;                              // [cell][source_terms]
  const double* source_basis = nullptr;                        // [source_terms][stride]
  int source_terms = 1;
  int stride = 0;                  // lane stride of the bases and faces
  const double* inflow = nullptr;  // [cell][lane] lagged angular inflow + own source
  /// The angular outflow rate, computed per cell: sum over a lane's (at most
  /// kOutflowFaces) direction faces of max(0, k . g), k [component][face][lane] signed
  /// outward and per unit solid angle (zero for a face a lane lacks, at a pole).
  const double* outflow_k[3] = {nullptr, nullptr, nullptr};
  /// Second order in angle (terms/angular_reconstruction.hpp): each face's value as a
  /// multiple mu of its upwind lane's psi, [cell][face slot][lane] as outflow_k and the
  /// couplings (both ends of a face hold its mu). Null: first order (mu = 1).
  const double* face_ratio = nullptr;
  std::ptrdiff_t ratio_stride = 0;  // doubles from one cell's block to the next's (ratio_block)
  double* const* psi = nullptr;     // [lane] -> [cell] previous sweep in, this sweep out
  double* row_psi =
      nullptr;  // [nx][stride + kRowBufferPad] scratch: one x-row's psi, zero in the padding
  double* moments = nullptr;             // [cell][moment_terms]
  const double* moment_basis = nullptr;  // [moment_terms][stride]
  int moment_terms = 1;
  /// Optional, for many moment terms: the basis as [lane][padded terms] (as BatchSweep's).
  const double* moment_basis_by_term = nullptr;
  double* x_face = nullptr;           // [nz * ny][stride]
  double* y_face = nullptr;           // [nz * nx][stride]
  double* z_face = nullptr;           // [ny * nx][stride]
  const double* eta2_cell = nullptr;  // [cell]
  const double* eta2_face[3] = {nullptr, nullptr,
                                nullptr};  // x [nz][ny][nx+1], y [nz][ny+1][nx], z [nz+1][ny][nx]
  const double* gradient = nullptr;        // [cell][3] grad ln eta, quadrature frame
  LaneCouplings coupling;
  double* rate = nullptr;                // [face] scratch: this cell's max(0, k . g)
  const std::uint16_t* order = nullptr;  // [cell][lane] upwind_orders
  double* numerator = nullptr;           // [lane] scratch
  double* denominator = nullptr;         // [lane] scratch
  double* source_of = nullptr;           // [lane] scratch
  double* removal_of = nullptr;          // [lane] scratch: sigma_t and the angular outflow
  double* cell_psi = nullptr;            // [lane] scratch
  int* repaired = nullptr;               // [lane] scratch
};
/// The doubles of a cell's face_ratio block for `lanes` lanes: a cache line more than its
/// values, so that writing one slot of every cell (as the ratios are computed, face by
/// face) does not step through memory at a power of two, whose lines share a cache set.
inline std::size_t ratio_block(std::size_t lanes) { return kOutflowFaces * lanes + kRowBufferPad; }

SweepCounters sweep_batch_refractive(const Block& block, const RefractiveBatch& batch,
                                     int dimension, SpatialScheme scheme, Fixup fixup = Fixup::on);

/// Each cell's lanes in increasing omega . g ([cell][lane], cells in index order): the
/// order RefractiveBatch solves them in. It depends only on the index field, so it is
/// sorted once per solve: an insertion sort per cell in every sweep cost ~15 % of the
/// refracting sweep (ordinate-bench RefractionCost, 24^3 x 128, 2 threads), its
/// branches hard to predict (about two moves per lane from one cell to the next).
/// `direction` [lane][3], `gradient` [cell][3]; `row_cells` cells per x-row (each row
/// starts from the previous row's first order, which is nearly sorted for it). At most
/// 65,536 lanes (the solver checks before it sorts in parallel).
std::vector<std::uint16_t> upwind_orders(const double* direction, int lanes, const double* gradient,
                                         std::size_t cells, std::size_t row_cells);

}  // namespace ordinate::sweep
