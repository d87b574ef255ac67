#pragma once
// Source iteration around the upwind sweep:  psi^{n+1} = L^{-1} (S psi^n + Q), where
// L is streaming plus total removal and S the discrete scattering operator.

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/core/boundary_conditions.hpp"
#include "solver/core/materials.hpp"
#include "solver/core/scene.hpp"

namespace ordinate {

/// The angular moments accumulated by the output sweep, per bin and cell, in this order:
/// integral of psi times {1, wx, wy, wz, wx wx, wx wy, wx wz, wy wy, wy wz, wz wz}.
inline constexpr int kOutputMoments = 10;
enum OutputMoment { kG = 0, kFx, kFy, kFz, kPxx, kPxy, kPxz, kPyy, kPyz, kPzz };

struct SolverOptions {
  SpatialScheme scheme = SpatialScheme::step;
  double tolerance = 1e-8;
  int max_iterations = 1000;
  int scattering_order = 8;
  int threads = 1;
};

/// What the problem consists of; the solver holds references, the caller owns them.
struct TransportProblem {
  const mesh::StructuredGrid& grid;
  const quadrature::ProductQuadrature& quadrature;
  const FrequencyBins& bins;
  const MaterialFields& materials;
  BoundaryConditions& boundaries;
};

struct IterationReport {
  int iteration;
  double change;
  double spectral_radius;
  double elapsed_seconds;
};
using IterationObserver = std::function<void(const IterationReport&)>;

/// Area-integrated partial currents through one face, per bin.
struct FaceCurrents {
  std::vector<double> inflow, outflow;
};

struct SolveResult {
  std::vector<double> moments;  // [bin][cell][kOutputMoments]
  std::array<FaceCurrents, 6> faces;
  int iterations = 0;           // source (or boundary) iterations before the output sweep
  int sweeps = 0;               // full-phase-space sweeps, output sweep included
  std::vector<double> change_history;
  double spectral_radius = 0.0; // estimated from successive changes; 0 when not iterated
  bool converged = false;
  std::string diagnosis;        // why it stopped when not converged
  double sweep_seconds = 0.0;
  std::size_t negative_fixups = 0;  // diamond cells repaired in the output sweep
  std::string scattering_kernel;    // "none", "isotropic" or "P<L> Henyey-Greenstein"
};

class TransportSolver {
 public:
  TransportSolver(const TransportProblem& problem, const SolverOptions& options);
  SolveResult solve(const IterationObserver& observer = {});

 private:
  struct AngularTerms;  // per-ordinate basis values for a source/moment pair
  double sweep(const AngularTerms& terms, const std::vector<double>& source, std::vector<double>& moments,
               SolveResult& result);
  void build_source(const std::vector<double>& scatter_moments, std::vector<double>& source) const;

  TransportProblem problem_;
  SolverOptions options_;
  std::vector<double> sigma_t_;  // [bin][cell]
  bool scattering_;
  int scatter_order_;            // 0 isotropic
  int scatter_terms_;            // (L + 1)^2
};

}  // namespace ordinate
