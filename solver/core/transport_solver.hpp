#pragma once
// Source iteration around the upwind sweep:  psi^{n+1} = L^{-1} (S psi^n + Q), where
// L is streaming plus total removal and S the discrete scattering operator.

#include <array>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/core/block_exchange.hpp"
#include "solver/core/diffusion.hpp"
#include "solver/core/sweep_plan.hpp"
#include "solver/linear/krylov.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/problem/transport_problem.hpp"
#include "solver/sweep/sweep_layout.hpp"
#include "solver/terms/term_set.hpp"

namespace ordinate {

/// The angular moments accumulated by the output sweep, per bin and cell, in this order:
/// integral of psi times {1, wx, wy, wz, wx wx, wx wy, wx wz, wy wy, wy wz, wz wz}.
inline constexpr int kOutputMoments = 10;
/// From this many moment terms on (harmonics), the sweep accumulates them a register of
/// terms at a time (SweepBatch::by_term): measured faster than per-term lane sums.
inline constexpr int kTermsByRegister = 16;
enum OutputMoment { kG = 0, kFx, kFy, kFz, kPxx, kPxy, kPxz, kPyy, kPyz, kPzz };

struct IterationReport {
  int iteration;
  double change;
  double spectral_radius;
  double elapsed_seconds;
};
using IterationObserver = std::function<void(const IterationReport&)>;

/// Area-integrated partial currents through one face, per bin; with wall maps (an
/// output sweep of TransportProblem::wall_maps) also the partial fluxes per unit area,
/// [bin][face cell] (face cells in BoundaryConditions' order).
struct FaceCurrents {
  std::vector<double> inflow, outflow;
  std::vector<double> inflow_map, outflow_map;
};

struct SolveResult {
  std::vector<double> moments;  // [bin][cell][kOutputMoments]
  /// The converged scattering moments [bin][cell][term] (empty without iteration): a warm
  /// start for a related solve (the error estimate's companions).
  std::vector<double> scatter_moments;
  std::array<FaceCurrents, 6> faces;
  int iterations = 0;  // source (or boundary) iterations before the output sweep
  int sweeps = 0;      // full-phase-space sweeps, output sweep included
  std::vector<double> change_history;
  double spectral_radius = 0.0;  // measured convergence factor per iteration; 0 when not iterated
  std::string method;            // how the fixed point was solved
  int diffusion_iterations = 0;  // conjugate-gradient iterations of the DSA solves
  bool converged = false;
  std::string diagnosis;       // why it stopped when not converged
  bool interrupted = false;    // stopped early on request (SIGINT, SIGTERM)
  bool input_invalid = false;  // a deck field became invalid mid-run (a transient's t): exit 1
  double sweep_seconds = 0.0;
  double dsa_seconds = 0.0;          // in the diffusion solves of the acceleration
  std::size_t negative_fixups = 0;   // diamond cells repaired in the output sweep
  std::string scattering_kernel;     // "none", "isotropic" or "P<L> Henyey-Greenstein"
  std::vector<std::string> terms;    // "name: reason" of each operator term the solve built
  std::optional<double> absorption;  // set when absorption depends on the direction
  /// Photons each registered term removes (registry.hpp), by registration index.
  std::array<double, kMaxRegisteredTerms> registered_loss{};
  /// First-collision runs: what tracing the uncollided flux cost.
  struct FirstCollisionCost {
    double seconds = 0.0;
    std::size_t rays = 0, targets = 0, source_boxes = 0;
    double cell_tolerance = 0.0, point_tolerance = 0.0;
    /// (gain - loss) / gain of each part: the collided solve conserves to round-off; the
    /// uncollided part closes to the quadrature error of its cell- and face-centre values.
    double collided_imbalance = 0.0, uncollided_imbalance = 0.0;
    /// Beams along curved rays: rays per resolved axis of each lit face cell, and the
    /// estimated quadrature error of the cells' G relative to the largest (NaN: none).
    int beam_samples = 0;
    double beam_quadrature_error = 0.0;
  };
  std::optional<FirstCollisionCost> first_collision;
};

class TransportSolver {
 public:
  TransportSolver(const TransportProblem& problem, const SolverOptions& options);
  /// `initial`: scattering moments to start from ([bin][cell][term], as a SolveResult
  /// returns them); ignored where its size does not match this solve's.
  SolveResult solve(const IterationObserver& observer = {},
                    const std::vector<double>* initial = nullptr);

 private:
  /// Basis values per ordinate: the source is expanded in `source_basis` and the sweep
  /// accumulates moments with `moment_basis` (weights folded in). Stored [ordinate][term].
  struct AngularBasis {
    int source_terms, moment_terms;
    std::vector<double> source_basis, moment_basis;
  };
  /// full: external emission and boundary sources drive the sweep; homogeneous: neither
  /// (the operator of the error equations: scattering and lagged faces only).
  enum class Drive { full, homogeneous };
  /// Sweeps inside the Krylov solve are linear: diamond without its fixup.
  enum class Linearity { repaired, linear };
  using Clock = std::chrono::steady_clock;

  /// What one thread sweeps with, allocated once per solver.
  struct ThreadBuffers {
    std::vector<double> moments;               // [bin][cell][term] this thread's share
    std::array<std::vector<double>, 3> faces;  // per axis [face cell][lane]
    std::vector<double> face_values;           // one ordinate's face, [face cell]
    std::vector<double> scratch;               // the kernel's lane temporaries
    std::vector<double> row_rows;  // [3][x cell][lane] the kernel's per-lane row buffers
    std::vector<const double*> sigma_rows, source_rows;
    std::vector<int> repaired;    // [lane] the refracting kernel's fixup flags
    std::vector<double> inflow;   // [cell][lane] a refracting batch's inflow
    std::vector<double> row_psi;  // [x cell][lane] a refracting batch's psi of one row
    std::vector<double> rate;     // [face] a refracting batch's coupling rates in a cell
    std::vector<double*> flux_rows;
    std::vector<double> padding_row;              // [cell] where padding lanes store psi
    std::array<std::vector<double>, 2> currents;  // [in/out][face * bins + bin]
    /// [in/out][face][bin][face cell] partial fluxes of an output sweep's wall maps
    /// (empty without them).
    std::array<std::array<std::vector<double>, 6>, 2> face_maps;
    std::size_t fixups = 0;
  };
  /// Per batch: the bases of AngularBasis transposed to [term][lane].
  struct BatchBases {
    std::vector<double> source, iterate_moments, output_moments;
    std::vector<double> iterate_moments_by_term;  // [lane][padded term], for many harmonics
    std::vector<double> output_moments_by_term;   // [lane][padded term]: G, F, P
    /// The by-term basis a sweep's moments use, or null (few terms: sums by lane).
    const double* moments_by_term(bool output) const {
      if (output) return output_moments_by_term.data();
      return iterate_moments_by_term.empty() ? nullptr : iterate_moments_by_term.data();
    }
  };

  /// One sweep: psi = L^-1 (source), accumulating `basis`'s moments into `moments`
  /// (solver/core/transport_sweep.cpp).
  void sweep(const AngularBasis& basis, const std::vector<double>& source,
             std::vector<double>& moments, Drive drive, SolveResult& result,
             Linearity linearity = Linearity::repaired);
  /// What one sweep reads and writes, decided at its start.
  struct Pass {
    const std::vector<double>* source = nullptr;
    Drive drive = Drive::full;
    Linearity linearity = Linearity::repaired;
    bool output = false, full = true;
    std::size_t K = 1, S = 1;            // moment and source terms
    std::size_t moment_values = 0;       // bins x cells x K: each thread's sums
    bool parallel_sums = false;          // cleared and summed over the threads
    const double* own_source = nullptr;  // [bin][ordinate][cell] per-lane source rows, or null
    double* flux_out = nullptr;          // where psi is stored, or null
  };
  /// A task's (bin, batch) items [begin, end) of a direction group, bin-major.
  struct Items {
    const std::vector<std::size_t>& group;
    std::size_t g_begin;
    SweepPlan::Pipeline pipeline;
    std::size_t task, begin, end;
    bool worth_threads;
    std::pair<std::size_t, std::size_t> of(std::size_t item) const {
      return {g_begin + item / group.size(), group[item % group.size()]};
    }
  };
  using Faces = std::array<double*, 3>;  // a batch's faces [axis][face cell][lane]
  Pass begin_pass(const AngularBasis& basis, const std::vector<double>& source, Drive drive,
                  Linearity linearity);
  void prepare_inflow(const Pass& pass, std::size_t g_begin, std::size_t g_end);
  void clear_thread_sums(const Pass& pass);
  void gather_thread_sums(const Pass& pass, std::vector<double>& moments,
                          SolveResult& result) const;
  void sweep_group(const Pass& pass, const std::vector<std::size_t>& group, std::size_t g_begin,
                   std::size_t g_end, std::size_t turn);
  // One (bin, batch) item in phases: the domain's inflow (enter), then slab by slab of
  // cells along the last axis the faces across ranks copied in, the sweep, the faces
  // across ranks copied out (BlockExchange::cross, sweep_slab), then the domain's outflow
  // (leave). A serial run has one slab and runs the phases back to back.
  void sweep_task_whole(const Pass& pass, const Items& items, int tag);
  void sweep_task_in_slabs(const Pass& pass, const Items& items, int tag);
  void enter(const Pass& pass, std::size_t g, const SweepBatch& batch, const Faces& faces,
             ThreadBuffers& tb);
  void leave(const Pass& pass, std::size_t g, const SweepBatch& batch, const Faces& faces,
             ThreadBuffers& tb);
  void sweep_slab(const Pass& pass, std::size_t g, std::size_t b, const Faces& faces,
                  ThreadBuffers& tb, const SweepPlan::Slab& slab);
  /// Batch `batch` of bin `bin` through the graded index (output: accumulate the output moments).
  void sweep_refractive(std::size_t batch, std::size_t bin, bool output,
                        const std::vector<double>& source, ThreadBuffers& buffers,
                        Linearity linearity);
  /// Second order in angle (Refraction::reconstruction): every face's value ratio mu
  /// from angular_state_ into face_ratios_, at each sweep's start. The sweep is then
  /// nonlinear, so solve() never hands it to GMRES (anderson_solve instead).
  void update_face_ratios();
  void build_face_ratios();
  void build_refraction();
  void build_thread_buffers();
  void build_source(const double* scatter_moments, std::vector<double>& source, Drive drive) const;
  /// DSA: adds D^-1 (sigma_s r V) to the isotropic moment, r the isotropic part of `residual`.
  void diffusion_correction(const std::vector<double>& residual, std::vector<double>& moments,
                            SolveResult& result) const;
  /// What source iteration hands GMRES so that taking over costs no sweep. In GMRES's
  /// unknowns x = [moments; stored faces; angular flux] a full sweep from x is A x + b:
  /// the first sweep from a zero state gives b (only its norm is kept), and the last one,
  /// from `before` to `after`, gives the residual of `before`, b - (I - A) before =
  /// after - before. `exact` only where every sweep was linear (no diamond fixup) and the
  /// start was zero.
  struct Handover {
    double b_norm = 0.0;
    std::vector<double> before, after;
    bool exact = false;
  };
  /// [moments; stored faces; angular flux], as GMRES orders its unknowns.
  void pack_unknowns(const std::vector<double>& moments, std::vector<double>& out) const;
  /// Returns true when it stopped early to hand over to GMRES (may_switch: the rate
  /// predicts more than kSwitchSweeps further sweeps); `handover`, where given, is then
  /// filled. The sweep that the measured rate (or `last_expected`, from the first sweep
  /// on) predicts to be the last accumulates the output moments as well: when it does
  /// converge, solve() needs no separate output sweep (output_swept_).
  bool source_iteration(std::vector<double>& scatter_moments, bool dsa, SolveResult& result,
                        const IterationObserver& observer, Clock::time_point t0,
                        bool may_switch = false, Handover* handover = nullptr,
                        bool last_expected = false);
  /// Where the first non-finite value of moments [bin][cell][stride] sits ("cell (i, j,
  /// k), bin g, ordinate d (mu, phi)"), or empty when all are finite. The ordinate comes
  /// from the stored psi or, where none is kept, from one diagnostic sweep of `source`
  /// (the source the moments were swept from) that stores it, up to kDiagnosticUnknowns.
  std::string non_finite(const std::vector<double>& moments, std::size_t stride,
                         const std::vector<double>& source);
  static constexpr std::size_t kDiagnosticUnknowns = std::size_t{1} << 25;
  /// After iteration `it` swept `swept` from `source`: true (with the diagnosis) where the
  /// run was asked to stop or the moments are not finite.
  bool stopped(const std::vector<double>& swept, const std::vector<double>& source, int it,
               SolveResult& result);
  /// The largest change of the scalar flux over its largest value (over every rank);
  /// `before` may be longer than `after` (GMRES's unknowns start with the moments).
  double relative_change(const std::vector<double>& before, const std::vector<double>& after) const;
  /// Why an iteration whose change stays of order one diverges, and what to use instead.
  std::string divergence(double change, bool dsa) const;
  /// warm: start from the current moments, stored faces and angular flux, or from
  /// `handover` where it is exact (then without sweeping for b or the first residual;
  /// its vectors are used up).
  void krylov_solve(std::vector<double>& scatter_moments, SolveResult& result,
                    const IterationObserver& observer, Clock::time_point t0, bool warm = false,
                    Handover* handover = nullptr);
  /// GMRES's solution x back into the moments, stored faces and angular flux, its counts
  /// and diagnosis; diamond then finishes with source iterations with the fixup.
  void finish_krylov(const GmresResult& g, int iterations_before, const std::vector<double>& x,
                     std::vector<double>& phi, SolveResult& result,
                     const IterationObserver& observer, Clock::time_point t0);
  static constexpr int kSwitchSweeps = 10;
  /// Source iteration (with DSA where `dsa`) accelerated by Anderson mixing
  /// (core/anderson.cpp): the solve of a nonlinear sweep, the second order in angle.
  void anderson_solve(std::vector<double>& scatter_moments, bool dsa, SolveResult& result,
                      const IterationObserver& observer, Clock::time_point t0);
  static constexpr int kAndersonDepth = 6;

  TransportProblem problem_;
  SolverOptions options_;
  TermSet terms_;
  PhaseShape shape_;
  int source_terms_ = 1;            // moments of the scattering source: 1, or the harmonics kept
  std::vector<double> sigma_t_;     // [bin][cell], or [bin][ordinate][cell]
  std::size_t sigma_t_stride_ = 0;  // cells when sigma_t is per ordinate
  AngularBasis iterate_basis_, output_basis_;
  // The output moments' G is the iterate's only moment (one isotropic source term whose
  // in-scatter needs no psi), so an output sweep can serve as an iteration.
  bool output_holds_iterate_ = false;
  bool output_swept_ = false;  // this solve's last iteration accumulated result.moments
  std::vector<double>
      external_inflow_;  // [bin][ordinate][cell] emission and history, when a term has them
  int threads_ = 1;
  static constexpr std::size_t kParallelUnknowns = 1 << 15;  // fewer run on one thread
  std::vector<BatchBases> batch_bases_;                      // [batch]
  std::vector<ThreadBuffers> thread_buffers_;                // [thread]
  std::vector<Refraction::BatchCoupling> couplings_;         // [batch], graded index only
  std::vector<Refraction::BatchCrossing> crossings_;         // [batch], graded index only
  std::vector<std::vector<std::uint16_t>>
      upwind_orders_;  // [bin][batch] -> [cell][lane], graded index only
  std::unique_ptr<DiffusionSolver>
      diffusion_;  // only when DSA is in use (across ranks: diffusion_ranks.hpp)
  /// Steady, with no negative emission or inflow: the exact scalar flux is non-negative,
  /// so a negative iterate is iteration error and is set to zero (a projection that
  /// never moves the iterate away from the solution).
  bool flux_non_negative_ = false;
  void project_non_negative(std::vector<double>& moments) const;
  const std::vector<double>* angular_source_;  // [bin][ordinate][cell] or null
  // Where a term stores psi: the current angular flux, and the per-sweep inflow of the
  // coupling terms (other bins; refraction adds its own batch by batch) plus the external one.
  std::vector<double> angular_state_, angular_inflow_;
  bool inflow_is_zero_ =
      false;  // this sweep's angular_inflow_ is zero (no own source, no other bin's)
  // Second order in angle (empty: first order): each (bin, batch)'s face ratios mu
  // [cell][face slot][lane] (RefractiveBatch::face_ratio), where the reconstruction
  // writes each face's, and the crossing faces' pointers into the sending batch's.
  std::vector<std::vector<double>> face_ratios_;                    // [bin * batches + batch]
  std::vector<AngularReconstruction::RatioTargets> ratio_targets_;  // [bin]
  std::vector<std::vector<const double*>> crossing_ratio_;  // [bin * batches + batch] -> [crossing]
  std::vector<std::vector<std::size_t>> crossing_ratio_stride_;  // [batch] -> [crossing]
  std::unique_ptr<SweepPlan> plan_;
  std::unique_ptr<BlockExchange> exchange_;  // a block of a distributed run only
  std::vector<std::array<std::vector<double>, 3>>
      item_faces_;                     // [item of a task][axis] faces kept between slabs
  double* diagnostic_flux_ = nullptr;  // set: a sweep also stores psi here (non_finite)
};

}  // namespace ordinate
