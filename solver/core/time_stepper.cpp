#include "solver/core/time_stepper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "solver/linear/ranks.hpp"
#include "solver/problem/phase_space.hpp"
#include "solver/terms/frequency_shift.hpp"

namespace ordinate {

TimeStepper::Steps TimeStepper::steps_of(const Simulation& sim) {
  const Scene& s = sim.scene();
  const double c = PhysicalConstants::of(s.units).c;  // each cell's group speed is c / n_g
  double h = sim.grid().spacing(0);
  for (int a = 1; a < sim.grid().dimension(); ++a) h = std::min(h, sim.grid().spacing(a));
  const auto& ng = sim.materials().group_index;
  const double eta_min = *std::min_element(ng.begin(), ng.end());
  const double wanted = s.time.step > 0.0 ? s.time.step : s.time.cfl * h * eta_min / c;
  const double steps = std::ceil((s.time.end - s.time.start) / wanted - 1e-9);
  if (!(steps <= kMaxTimeSteps))  // also catches a step that is not finite
    throw MaterialError(
        "time.cfl gives " + std::to_string(steps) + " steps, more than the limit of " +
        std::to_string(static_cast<long long>(kMaxTimeSteps)) + ": raise cfl or shorten the run");
  const int count = std::max(1, static_cast<int>(steps));
  return {count, (s.time.end - s.time.start) / count};
}

TimeStepper::TimeStepper(Simulation& sim) : sim_(sim) {
  const Scene& s = sim.scene();
  speed_ = PhysicalConstants::of(s.units).c;
  const Steps steps = steps_of(sim);
  steps_ = steps.count;
  dt_ = steps.length;
  const std::size_t n = sim.bins().count() * sim.quadrature().size() * sim.grid().cell_count();
  psi_ = s.time.initial
             ? evaluate_radiance_field(*s.time.initial, sim.grid(), sim.bins(), sim.quadrature())
             : std::vector<double>(n, 0.0);
}

std::vector<double> TimeStepper::initial_moments() const {
  const auto& quad = sim_.quadrature();
  const std::size_t nc = sim_.grid().cell_count(), nd = quad.size(), nb = sim_.bins().count();
  const PhaseShape shape{nb, nd, nc};
  std::vector<double> raw(nb * nc * kOutputMoments, 0.0);
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t d = 0; d < nd; ++d) {
      const glm::dvec3 w = quad[d].omega;
      const double basis[kOutputMoments] = {1.0,       w.x,       w.y,       w.z,       w.x * w.x,
                                            w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z};
      for (std::size_t c = 0; c < nc; ++c) {
        const double psi = quad[d].weight * psi_[shape.index(g, d, c)];
        for (int k = 0; k < kOutputMoments; ++k)
          raw[(g * nc + c) * kOutputMoments + k] += basis[k] * psi;
      }
    }
  return raw;
}

void TimeStepper::frequency_shift(const std::vector<double>& eta_old,
                                  const std::vector<double>& eta_new, TimeTerm& term,
                                  std::vector<double>& loss) const {
  // nu-dot = -(nu v / c) d(eta)/dt, upwind: photons leave bin a for its downwind neighbour
  // b at the rate nu_a |nu-dot / nu| / |nu_a - nu_b|, so that the mean photon energy
  // drifts at exactly nu-dot (nu eta constant; exact in rate for any bins). In the
  // radiance equation bin a loses nu_a |d(eta_a)/dt| / (c |nu_a - nu_b|) L_a and b gains
  // nu_b / nu_a of it: photons are conserved, energy changes. Past the first or last
  // edge (no neighbour) the rate uses the edge, nu_e / dnu_a: frequency leakage.
  const FrequencyBins& bins = sim_.bins();
  const std::size_t nb = bins.count(), nc = sim_.grid().cell_count();
  std::fill(term.gain_from_above.begin(), term.gain_from_above.end(), 0.0);
  std::fill(term.gain_from_below.begin(), term.gain_from_below.end(), 0.0);
  std::fill(loss.begin(), loss.end(), 0.0);
  leaking_.assign(nb * nc, 0);
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t c = 0; c < nc; ++c) {
      const double rate =
          (eta_new[g * nc + c] - eta_old[g * nc + c]) / (dt_ * speed_);  // d(eta)/dt / c
      if (rate == 0.0) continue;
      const bool red = rate > 0.0;  // rising index: photons move down in frequency
      const bool last = red ? g == 0 : g + 1 == nb;
      const double out =
          last ? (red ? bins.edges[g] : bins.edges[g + 1]) * std::abs(rate) / bins.width(g)
               : bins.center(g) * std::abs(rate) /
                     std::abs(bins.center(g) - bins.center(red ? g - 1 : g + 1));
      loss[g * nc + c] = out;
      leaking_[g * nc + c] = (red && g == 0) || (!red && g + 1 == nb);
      if (red && g > 0)
        term.gain_from_above[(g - 1) * nc + c] = bins.center(g - 1) / bins.center(g) * out;
      if (!red && g + 1 < nb)
        term.gain_from_below[(g + 1) * nc + c] = bins.center(g + 1) / bins.center(g) * out;
    }
}

void TimeStepper::resume(State state) {
  if (state.psi.size() != psi_.size() ||
      (state.step > 1 && state.psi_previous.size() != psi_.size()) || state.step < 0 ||
      state.step >= steps_)
    throw std::invalid_argument("checkpoint does not fit this problem (sizes or step)");
  first_step_ = state.step + 1;
  psi_ = std::move(state.psi);
  psi_previous_ = std::move(state.psi_previous);
}

void TimeStepper::history_source(const StepWeights& w, const std::vector<double>& ng_now,
                                 const std::vector<double>& ng_before, std::vector<double>& source,
                                 int threads, bool parallel) const {
  const std::size_t nc = sim_.grid().cell_count(), nd = sim_.quadrature().size(),
                    nb = sim_.bins().count();
  const bool bdf2 = w.bdf2;
  const double h1 = w.h1, h2 = w.h2, inv = w.inv;
  // Per bin and ordinate, a run of cells (an index split per value by / and % cost
  // ~15 % of a transient run's time, measured on the line-source deck), the rows
  // shared among the run's threads.
  const auto rows = static_cast<std::ptrdiff_t>(nb * nd);
#pragma omp parallel for schedule(static) num_threads(threads) if (parallel)
  for (std::ptrdiff_t r = 0; r < rows; ++r) {
    const std::size_t g = static_cast<std::size_t>(r) / nd;
    const std::size_t base = static_cast<std::size_t>(r) * nc;
    const double* n_now = ng_now.data() + g * nc;
    const double* now = psi_.data() + base;
    double* out = source.data() + base;
    if (bdf2) {
      const double* n_before = ng_before.data() + g * nc;
      const double* before = psi_previous_.data() + base;
#pragma omp simd
      for (std::size_t c = 0; c < nc; ++c)
        out[c] = (h1 * n_now[c] * now[c] + h2 * n_before[c] * before[c]) * inv;
    } else {
#pragma omp simd
      for (std::size_t c = 0; c < nc; ++c) out[c] = h1 * n_now[c] * now[c] * inv;
    }
  }
}

void TimeStepper::add_step_balance(const StepWeights& w, const std::vector<double>& next,
                                   const std::vector<double>& ng_now,
                                   const std::vector<double>& ng_before,
                                   const std::vector<double>& shift_loss, const TimeTerm& term,
                                   int threads, bool parallel, Balance& balance) const {
  const auto& quad = sim_.quadrature();
  const MaterialFields& m = sim_.materials();
  const std::size_t nc = sim_.grid().cell_count(), nd = quad.size(), nb = sim_.bins().count();
  const PhaseShape shape{nb, nd, nc};
  const double volume = sim_.grid().cell_volume();
  const bool shifting = term.shifts();
  const bool bdf2 = w.bdf2;
  const double a0 = w.a0, h1 = w.h1, h2 = w.h2, inv = w.inv;
  const auto rows = static_cast<std::ptrdiff_t>(nb * nd);
  std::vector<double> row_storage(nb * nd, 0.0), row_content(nb * nd, 0.0);
  // Each row's sums in parallel (no frequency shift: storage alone), then added up in
  // row order as before, so the balance is bitwise the serial one.
  if (!shifting) {
#pragma omp parallel for schedule(static) num_threads(threads) if (parallel)
    for (std::ptrdiff_t r = 0; r < rows; ++r) {
      const std::size_t g = static_cast<std::size_t>(r) / nd,
                        base = static_cast<std::size_t>(r) * nc;
      double storage = 0.0, content = 0.0;
      // The storage alone, in vector sums (a scalar sum's chain of adds was most of
      // the stepper's own time on the line-source deck).
      const double* ng_next = m.group_index.data() + g * nc;
      const double* n_now = ng_now.data() + g * nc;
      const double* level = next.data() + base;
      const double* now = psi_.data() + base;
      if (bdf2) {
        const double* n_before = ng_before.data() + g * nc;
        const double* before = psi_previous_.data() + base;
#pragma omp simd reduction(+ : storage, content)
        for (std::size_t c = 0; c < nc; ++c) {
          storage +=
              a0 * ng_next[c] * level[c] - h1 * n_now[c] * now[c] - h2 * n_before[c] * before[c];
          content += std::abs(a0 * ng_next[c] * level[c]);
        }
      } else {
#pragma omp simd reduction(+ : storage, content)
        for (std::size_t c = 0; c < nc; ++c) {
          storage += a0 * ng_next[c] * level[c] - h1 * n_now[c] * now[c];
          content += std::abs(a0 * ng_next[c] * level[c]);
        }
      }
      row_storage[static_cast<std::size_t>(r)] = storage;
      row_content[static_cast<std::size_t>(r)] = content;
    }
  }
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t d = 0; d < nd; ++d) {
      const std::size_t base = shape.row(g, d);
      double storage = 0.0, loss = 0.0, gain = 0.0, leakage = 0.0, content = 0.0;
      if (!shifting) {
        storage = row_storage[shape.row_number(g, d)];
        content = row_content[shape.row_number(g, d)];
      } else {
        for (std::size_t c = 0; c < nc; ++c) {
          const std::size_t gc = g * nc + c;
          storage += a0 * m.group_index[gc] * next[base + c] - h1 * ng_now[gc] * psi_[base + c] -
                     (bdf2 ? h2 * ng_before[gc] * psi_previous_[base + c] : 0.0);
          content += std::abs(a0 * m.group_index[gc] * next[base + c]);
          loss += shift_loss[gc] * next[base + c];
          if (leaking_[gc]) leakage += shift_loss[gc] * next[base + c];
          if (g + 1 < nb) gain += term.gain_from_above[gc] * next[shape.index(g + 1, d, c)];
          if (g > 0) gain += term.gain_from_below[gc] * next[shape.index(g - 1, d, c)];
        }
      }
      balance.storage += quad[d].weight * storage * volume * inv;
      balance.storage_scale += quad[d].weight * content * volume * inv;
      balance.frequency_gain += quad[d].weight * gain * volume;
      balance.frequency_loss += quad[d].weight * loss * volume;
      balance.frequency_leakage += quad[d].weight * leakage * volume;
    }
}

SolveResult TimeStepper::run(const std::function<void(const StepReport&)>& on_step,
                             const IterationObserver& observer) {
  const Scene& s = sim_.scene();
  const auto& quad = sim_.quadrature();
  const MaterialFields& m = sim_.materials();  // follows set_time
  const std::size_t nc = sim_.grid().cell_count(), nb = sim_.bins().count();
  const bool refresh = sim_.time_dependent_fields();
  const bool shifting = FrequencyShift::needed(s);
  // The fields at the last completed level (and the one before it, for BDF2 and the
  // index's history): the start, or where a resumed run left off.
  const int done = first_step_ - 1;
  if (refresh) sim_.set_time(s.time.start + std::max(done - 1, 0) * dt_);
  std::vector<double> ng_before = m.group_index;
  if (refresh && done > 0) sim_.set_time(s.time.start + done * dt_);
  std::vector<double> next(psi_.size(), 0.0), shift_loss(nb * nc, 0.0);
  std::vector<double> ng_now = m.group_index, eta_now = m.eta;
  TimeTerm term;
  term.removal.resize(nb * nc);
  term.source.resize(psi_.size());
  term.angular_flux = &next;
  if (shifting) {
    term.gain_from_above.assign(nb * nc, 0.0);
    term.gain_from_below.assign(nb * nc, 0.0);
  }
  SolveResult result;
  const int threads = std::max(1, sim_.threads());
  const bool parallel = threads > 1 && psi_.size() >= (std::size_t{1} << 16);
  for (int step = first_step_; step <= steps_; ++step) {
    const bool bdf2 = s.time.scheme == TimeScheme::bdf2 && step > 1;
    const double a0 = bdf2 ? 1.5 : 1.0, h1 = bdf2 ? 2.0 : 1.0, h2 = bdf2 ? -0.5 : 0.0;
    if (refresh) {
      const double t = s.time.start + step * dt_;
      std::string invalid;
      try {
        sim_.set_time(t);
      } catch (const MaterialError& e) {
        invalid = e.what();
      }
      // A block of a distributed run stops with the others when a field fails in any.
      if (sim_.distributed() && linear::any_over_ranks(!invalid.empty()) && invalid.empty())
        invalid = "a field in another rank's block is invalid";
      if (!invalid.empty()) {
        result.converged = false;
        result.input_invalid = true;
        char when[96];
        std::snprintf(when, sizeof when, " at t = %.9g (step %d of %d)", t, step, steps_);
        result.diagnosis =
            invalid + when + "; the run stopped after step " + std::to_string(step - 1);
        return result;
      }
    }
    if (shifting) frequency_shift(eta_now, m.eta, term, shift_loss);
    // d(L / v)/dt with v = c / n_g at each time level: removal a0 n_g^{n+1} / (c dt),
    // history (h1 n_g^n L^n + h2 n_g^{n-1} L^{n-1}) / (c dt).
    const double inv = 1.0 / (speed_ * dt_);
    for (std::size_t gc = 0; gc < nb * nc; ++gc)
      term.removal[gc] = a0 * inv * m.group_index[gc] + shift_loss[gc];
    history_source({bdf2, a0, h1, h2, inv}, ng_now, ng_before, term.source, threads, parallel);
    result = sim_.solve(&term, observer);
    Balance balance = compute_balance(result, m, sim_.grid(), quad);
    add_step_balance({bdf2, a0, h1, h2, inv}, next, ng_now, ng_before, shift_loss, term, threads,
                     parallel, balance);
    std::swap(psi_previous_, psi_);
    psi_.resize(next.size());
    const auto values = static_cast<std::ptrdiff_t>(next.size());
#pragma omp parallel for schedule(static) num_threads(threads) if (parallel)
    for (std::ptrdiff_t i = 0; i < values; ++i)
      psi_[static_cast<std::size_t>(i)] = next[static_cast<std::size_t>(i)];
    ng_before = ng_now;
    ng_now = m.group_index;
    eta_now = m.eta;
    on_step({step, s.time.start + step * dt_, result, balance});
    if (!result.converged) break;
  }
  return result;
}

}  // namespace ordinate
