// The fixed point psi = L^-1 (S psi + Q) of TransportSolver, three ways: source
// iteration, source iteration with a diffusion synthetic correction, and GMRES on
// (I - L^-1 S) phi = L^-1 Q with the sweep as operator and DSA as right preconditioner.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "solver/core/format.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/linear/krylov.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/problem/interruption.hpp"

namespace ordinate {
namespace {

/// Relative residual to which each DSA diffusion solve is taken.
constexpr double kDiffusionTolerance = 1e-3;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string unconverged(int iterations, double last, double tolerance, double rate) {
  std::string more;
  if (rate > 0.0 && rate < 1.0 && last > tolerance && std::isfinite(last))
    more = "; at the measured rate " + three_digits(rate) + " per iteration about " +
           std::to_string(
               static_cast<long long>(std::ceil(std::log(tolerance / last) / std::log(rate)))) +
           " more iterations would be needed";
  else if (rate >= 1.0)
    more = "; the rate is " + three_digits(rate) +
           " (>= 1): the problem may have no steady state (no absorption or leakage)";
  return "not converged after " + std::to_string(iterations) + " iterations: change " +
         three_digits(last) + " > tolerance " + three_digits(tolerance) + more;
}

}  // namespace

std::string TransportSolver::non_finite(const std::vector<double>& moments, std::size_t stride,
                                        const std::vector<double>& source) {
  const std::size_t nc = problem_.grid.cell_count(), nd = problem_.quadrature.size(),
                    nb = problem_.bins.count();
  for (std::size_t i = 0; i < moments.size(); i += stride) {
    if (std::isfinite(moments[i])) continue;
    const std::size_t g = i / stride / nc, c = i / stride % nc;
    const std::size_t nx = problem_.grid.cells(0), ny = problem_.grid.cells(1);
    std::string where = "cell (" + std::to_string(c % nx) + ", " + std::to_string(c / nx % ny) +
                        ", " + std::to_string(c / (nx * ny)) + "), bin " + std::to_string(g);
    // The first ordinate whose radiance is not finite there: from the stored psi, or
    // from one more sweep of the same source that keeps it (off the fast path: this
    // runs once, when the run is already lost).
    std::vector<double> swept;
    const std::vector<double>* psi = angular_state_.empty() ? nullptr : &angular_state_;
    if (!psi && shape_.size() <= kDiagnosticUnknowns) {
      swept.assign(shape_.size(), 0.0);
      diagnostic_flux_ = swept.data();
      SolveResult scratch;
      std::vector<double> scratch_moments(nb * nc * kOutputMoments, 0.0);
      sweep(output_basis_, source, scratch_moments, Drive::full, scratch);
      diagnostic_flux_ = nullptr;
      psi = &swept;
    }
    if (!psi) return where;
    for (std::size_t d = 0; d < nd; ++d)
      if (!std::isfinite((*psi)[shape_.index(g, d, c)])) {
        char dir[96];
        std::snprintf(dir, sizeof dir, ", ordinate %zu (mu %.4g, phi %.4g)", d,
                      problem_.quadrature[d].mu, problem_.quadrature[d].phi);
        return where + dir;
      }
    return where +
           ", every ordinate's radiance finite there (the value overflows after the sweep: in the "
           "sum over ordinates or the acceleration)";
  }
  return {};
}

void TransportSolver::diffusion_correction(const std::vector<double>& residual,
                                           std::vector<double>& moments,
                                           SolveResult& result) const {
  const MaterialFields& m = problem_.materials;
  const std::size_t nc = m.cells, S = static_cast<std::size_t>(source_terms_);
  const double volume = problem_.grid.cell_volume();
  std::vector<double> rhs(m.bins * nc), e(m.bins * nc);
  for (std::size_t gc = 0; gc < m.bins * nc; ++gc)
    rhs[gc] = m.sigma_s[gc] * residual[gc * S] * volume;
  // A correction need not be exact: the fixed point does not depend on it, and GMRES
  // keeps the preconditioned directions (flexible GMRES). 1e-3 leaves the outer
  // iteration counts unchanged (measured: the 100-mfp box, ordinate-bench's deck, and
  // the rates of tests/stability/dsa_test.cpp) at 55-65 % of the CG work of 1e-6.
  const auto t0 = Clock::now();
  const int iterations = diffusion_->solve(rhs.data(), e.data(), kDiffusionTolerance);
  for (std::size_t gc = 0; gc < m.bins * nc; ++gc) moments[gc * S] += e[gc];
  result.diffusion_iterations += iterations;
  result.dsa_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
}

void TransportSolver::pack_unknowns(const std::vector<double>& moments,
                                    std::vector<double>& out) const {
  const BoundaryConditions& bc = problem_.boundaries;
  const std::size_t np = moments.size(), nf = bc.state_size();
  out.resize(np + nf + angular_state_.size());
  std::copy(moments.begin(), moments.end(), out.begin());
  bc.save_state(out.data() + np);
  std::copy(angular_state_.begin(), angular_state_.end(),
            out.begin() + static_cast<std::ptrdiff_t>(np + nf));
}

bool TransportSolver::stopped(const std::vector<double>& swept, const std::vector<double>& source,
                              int it, SolveResult& result) {
  result.iterations = it;
  if (problem_.ranks ? linear::any_over_ranks(stop_requested()) : stop_requested()) {
    result.interrupted = true;
    result.diagnosis =
        "interrupted (SIGINT or SIGTERM) after iteration " + std::to_string(it) + ", not converged";
    return true;
  }
  // std::max drops a NaN: a field that is not finite must stop the run, not pass as
  // converged with change 0.
  std::string where = non_finite(swept, static_cast<std::size_t>(source_terms_), source);
  if (problem_.ranks && linear::any_over_ranks(!where.empty()) && where.empty())
    where = "a cell of another rank";
  if (where.empty()) return false;
  result.diagnosis = "the solution is not finite (NaN or overflow) at " + where +
                     " after iteration " + std::to_string(it) +
                     "; check the deck's sources, coefficients and time step for extreme values";
  return true;
}

double TransportSolver::relative_change(const std::vector<double>& before,
                                        const std::vector<double>& after) const {
  const std::size_t S = static_cast<std::size_t>(source_terms_), n = after.size() / S;
  double diff = 0.0, norm = 0.0;
  for (std::size_t gc = 0; gc < n; ++gc) {
    diff = std::max(diff, std::abs(after[gc * S] - before[gc * S]));
    norm = std::max(norm, std::abs(after[gc * S]));
  }
  if (problem_.ranks) diff = linear::max_over_ranks(diff), norm = linear::max_over_ranks(norm);
  return norm > 0.0 ? diff / norm : diff;
}

std::string TransportSolver::divergence(double change, bool dsa) const {
  return "the iteration diverges: the relative change stayed above 0.5 for 10 iterations (last " +
         three_digits(change) + ")" +
         (!dsa ? ""
          : problem_.boundaries.lagged()
              ? "; DSA corrects the scattering but not the inflow lagged a pass at the " +
                    std::string(problem_.boundaries.lag_reason()) +
                    ", and diverges with it: use solver.acceleration = \"gmres\", whose unknowns "
                    "include those faces"
              : "; use solver.acceleration = \"gmres\"");
}

bool TransportSolver::source_iteration(std::vector<double>& phi, bool dsa, SolveResult& result,
                                       const IterationObserver& observer, Clock::time_point t0,
                                       bool may_switch, Handover* handover, bool last_expected) {
  const std::size_t S = static_cast<std::size_t>(source_terms_);
  const std::size_t n = phi.size() / S;  // bins x cells
  // Continues the count (and keeps the method) when it polishes a Krylov solution.
  const int start = result.iterations;
  if (result.method.empty()) result.method = dsa ? "source iteration + DSA" : "source iteration";
  std::vector<double> source(phi.size()), half(phi.size()), residual(phi.size());
  double last = 0.0, previous_rate = -1.0;
  // The sweep predicted to be the last is an output sweep (G, F, P and the face
  // currents): if it converges, the solve is done without one more sweep. A wrong guess
  // costs only the output moments' sums.
  bool as_output = last_expected && output_holds_iterate_;
  // A hand-over needs each sweep's start and result as GMRES's unknowns (one copy per
  // sweep, a few per cent of a refracting sweep) and b from a first sweep from zero.
  const bool record = may_switch && handover && !dsa;
  bool exact = true;  // a zero start, and no sweep repaired a diamond outflow
  if (record) {
    pack_unknowns(phi, handover->after);
    exact = std::all_of(handover->after.begin(), handover->after.end(),
                        [](double v) { return v == 0.0; });
  }
  for (int it = start + 1; it <= options_.max_iterations; ++it) {
    if (record) std::swap(handover->before, handover->after);
    build_source(phi.data(), source, Drive::full);
    if (as_output) {
      sweep(output_basis_, source, result.moments, Drive::full, result);
      for (std::size_t gc = 0; gc < n; ++gc) half[gc] = result.moments[gc * kOutputMoments];
    } else {
      sweep(iterate_basis_, source, half, Drive::full, result);
    }
    if (record) {
      pack_unknowns(half, handover->after);
      exact = exact && result.negative_fixups == 0;
      if (it == start + 1) {
        double sum = 0.0;
        for (double v : handover->after) sum += v * v;
        handover->b_norm = std::sqrt(problem_.ranks ? linear::sum_over_ranks(sum) : sum);
      }
    }
    if (dsa) {
      for (std::size_t i = 0; i < phi.size(); ++i) residual[i] = half[i] - phi[i];
      diffusion_correction(residual, half, result);
      project_non_negative(half);
    }
    if (stopped(half, source, it, result)) return false;
    const double change = relative_change(phi, half);
    phi.swap(half);
    result.iterations = it;
    result.change_history.push_back(change);
    const double rate =
        it > start + 2 && last > 0.0 ? change / last : -1.0;  // < 0: not measured yet
    if (rate >= 0.0) result.spectral_radius = rate;
    last = change;
    if (observer) observer({it, change, result.spectral_radius, seconds_since(t0)});
    if (!std::isfinite(change)) {
      result.diagnosis =
          "the iteration produced a non-finite value (NaN or overflow) at iteration " +
          std::to_string(it);
      return false;
    }
    if (change <= options_.tolerance) {
      result.converged = true;
      output_swept_ = as_output;
      return false;
    }
    // The next change, at the slower of the last two measured rates.
    const double slower = std::max(rate, previous_rate);
    as_output = output_holds_iterate_ && rate >= 0.0 && previous_rate >= 0.0 && slower < 1.0 &&
                change * slower <= options_.tolerance;
    previous_rate = rate;
    if (may_switch && it >= start + 4 && result.spectral_radius > 0.0 &&
        result.spectral_radius < 1.0 &&
        std::log(options_.tolerance / change) / std::log(result.spectral_radius) > kSwitchSweeps) {
      // Every rank takes the same way into GMRES (its sweeps are collective).
      if (record) handover->exact = problem_.ranks ? !linear::any_over_ranks(!exact) : exact;
      return true;
    }
    // Relative changes of order one, ten times running, mean the field is growing
    // geometrically rather than settling.
    const std::size_t h = result.change_history.size();
    if (h >= 15 && std::all_of(result.change_history.end() - 10, result.change_history.end(),
                               [](double c) { return c >= 0.5; })) {
      result.diagnosis = divergence(change, dsa);
      return false;
    }
  }
  result.diagnosis =
      unconverged(options_.max_iterations, last, options_.tolerance, result.spectral_radius) +
      (result.method == "source iteration"
           ? " (solver.acceleration = \"gmres\" may converge faster)"
           : "");
  return false;
}

void TransportSolver::krylov_solve(std::vector<double>& phi, SolveResult& result,
                                   const IterationObserver& observer, Clock::time_point t0,
                                   bool warm, Handover* handover) {
  // Unknown x = [scattering moments; stored boundary outflows]: with the lagged faces in
  // the vector, one homogeneous sweep is a linear map x -> A x.
  BoundaryConditions& bc = problem_.boundaries;
  const std::size_t np = phi.size(), nb = bc.state_size() + angular_state_.size();
  const std::size_t nf = bc.state_size();  // stored faces; the angular flux follows them
  const std::string gmres_name =
      "GMRES(" + std::to_string(options_.krylov_restart) + ")" + (diffusion_ ? " + DSA" : "");
  result.method = !warm                   ? gmres_name
                  : result.method.empty() ? gmres_name + " from a given start"
                                          : result.method + ", then " + gmres_name;
  const int iterations_before = result.iterations;
  const std::size_t n = np + nb;
  const bool handed_over =
      handover && handover->exact && handover->b_norm > 0.0 && handover->after.size() == n;
  std::vector<double> source(np), moments(np), b(handed_over ? 0 : n, 0.0), x(n, 0.0), guess;
  if (warm && !handed_over) {
    guess = phi;
    guess.resize(np + nb);
    bc.save_state(guess.data() + np);
    std::copy(angular_state_.begin(), angular_state_.end(),
              guess.begin() + static_cast<std::ptrdiff_t>(np + nf));
  }

  auto apply_sweep = [&](const double* in, double* out, Drive drive) {
    bc.load_state(in + np);
    std::copy(in + np + nf, in + n, angular_state_.begin());
    build_source(in, source, drive);
    sweep(iterate_basis_, source, moments, drive, result, Linearity::linear);
    std::copy(moments.begin(), moments.end(), out);
    bc.save_state(out + np);
    std::copy(angular_state_.begin(), angular_state_.end(), out + np + nf);
  };
  // Taken over from source iteration without a sweep: GMRES solves for the correction d
  // of the last sweep's start x0, (I - A) d = b - (I - A) x0 = after - before, from d = 0
  // (no product for the first residual), its residuals measured against ||b||.
  if (handed_over) {
    std::vector<double>& rhs = handover->after;  // becomes after - before in place
    for (std::size_t i = 0; i < n; ++i) rhs[i] -= handover->before[i];
  } else {
    apply_sweep(x.data(), b.data(),
                Drive::full);  // b = L^-1 Q with no scattering and empty stored faces
    if (warm) x = guess;
  }
  const VectorMap system = [&](const double* in, double* out) {
    apply_sweep(in, out, Drive::homogeneous);
    for (std::size_t i = 0; i < n; ++i) out[i] = in[i] - out[i];
  };
  VectorMap precondition;
  std::vector<double> corrected;
  if (diffusion_)
    precondition = [&](const double* in, double* out) {
      std::copy(in, in + n, out);
      corrected.assign(in, in + np);
      diffusion_correction(corrected, corrected, result);
      std::copy(corrected.begin(), corrected.end(), out);
    };
  auto report = [&](const GmresReport& r) {
    result.change_history.push_back(r.relative_residual);
    if (observer) {
      const double rate = std::pow(r.relative_residual, 1.0 / r.iteration);
      observer({r.iteration, r.relative_residual, rate, seconds_since(t0)});
    }
    return std::isfinite(r.relative_residual) &&
           !(problem_.ranks ? linear::any_over_ranks(stop_requested()) : stop_requested());
  };
  const GmresResult g =
      gmres(system, precondition, handed_over ? handover->after : b, x, options_.tolerance,
            options_.max_iterations, options_.krylov_restart, report, problem_.ranks != nullptr,
            handed_over ? handover->b_norm : 0.0);
  if (handed_over)
    for (std::size_t i = 0; i < n; ++i) x[i] += handover->before[i];
  finish_krylov(g, iterations_before, x, phi, result, observer, t0);
}

void TransportSolver::finish_krylov(const GmresResult& g, int iterations_before,
                                    const std::vector<double>& x, std::vector<double>& phi,
                                    SolveResult& result, const IterationObserver& observer,
                                    Clock::time_point t0) {
  BoundaryConditions& bc = problem_.boundaries;
  const std::size_t np = phi.size(), nf = bc.state_size();
  result.iterations = iterations_before + g.iterations;
  result.converged = g.converged;
  const double last = g.residual_history.empty() ? 0.0 : g.residual_history.back();
  result.spectral_radius =
      g.iterations > 0 && last > 0.0 ? std::pow(last, 1.0 / g.iterations) : 0.0;
  std::copy(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(np), phi.begin());
  bc.load_state(x.data() + np);
  std::copy(x.begin() + static_cast<std::ptrdiff_t>(np + nf), x.end(), angular_state_.begin());
  const bool interrupted =
      problem_.ranks ? linear::any_over_ranks(stop_requested()) : stop_requested();
  if (interrupted && !g.converged) {
    result.interrupted = true;
    result.diagnosis = "interrupted (SIGINT or SIGTERM) after GMRES iteration " +
                       std::to_string(g.iterations) + ", not converged";
  } else if (!std::isfinite(last)) {
    result.diagnosis =
        "GMRES produced a non-finite residual at iteration " + std::to_string(g.iterations);
  } else if (!g.converged) {
    result.diagnosis = unconverged(g.iterations, last, options_.tolerance, result.spectral_radius);
  } else if (options_.scheme == SpatialScheme::diamond) {
    // GMRES solved linear diamond; source iterations with the fixup finish the repaired
    // problem from there (one iteration when no outflow goes negative).
    result.converged = false;
    result.method +=
        ", then source iteration" + std::string(diffusion_ ? " + DSA" : "") + " with fixup";
    const double rate = result.spectral_radius;
    source_iteration(phi, diffusion_ != nullptr, result, observer, t0, false, nullptr, true);
    result.spectral_radius = rate;
  }
}

}  // namespace ordinate
