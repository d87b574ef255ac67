#include "solver/app/companions.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "solver/app/refinement.hpp"
#include "solver/core/probes.hpp"
#include "solver/core/time_stepper.hpp"
#include "solver/io/deck_reader.hpp"

namespace ordinate::app {
namespace {

/// What a companion hands back: its outputs (in named_outputs' order) and G per cell.
struct CompanionResult {
  Companion record;
  std::vector<NamedOutput> outputs;  // every one (the run's list may leave negligible ones out)
  std::vector<double> incident_radiation;
  std::vector<double> scatter_moments;  // converged: the next coarser companion's start
  std::unique_ptr<mesh::StructuredGrid> grid;
};

double value_of(const CompanionResult& r, const std::string& name) {
  for (const NamedOutput& o : r.outputs)
    if (o.name == name) return o.value;
  throw std::logic_error("companion lacks the output " + name);
}

CompanionResult solve_companion(const Scene& scene, int threads, const std::vector<double>* initial,
                                std::shared_ptr<FirstCollision> traced) {
  SolvedScene solved = solve_scene(scene, threads, initial, std::move(traced));
  CompanionResult out;
  out.record.seconds = solved.seconds;
  out.record.iterations = solved.result.iterations;
  out.record.converged = solved.result.converged;
  out.outputs = named_outputs(*solved.sim, solved.moments, solved.balance, true);
  out.incident_radiation = std::move(solved.moments.incident_radiation);
  out.scatter_moments = std::move(solved.result.scatter_moments);
  out.grid = std::make_unique<mesh::StructuredGrid>(solved.sim->grid());
  return out;
}

/// Scattering moments [bin][cell][term] of a fine grid averaged onto a grid with half its
/// cells along every axis it resolves: a companion's starting point. Empty where the
/// grids do not nest that way.
std::vector<double> restrict_moments(const mesh::StructuredGrid& fine,
                                     const std::vector<double>& moments, std::size_t bins,
                                     const Scene& coarse) {
  const mesh::StructuredGrid grid(coarse.dimension, coarse.cells, coarse.lower, coarse.upper);
  std::array<std::size_t, 3> ratio{1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    const std::size_t nf = fine.cells(a), nc = grid.cells(a);
    if (nf != nc && nf != 2 * nc) return {};
    ratio[static_cast<std::size_t>(a)] = nf / nc;
  }
  const std::size_t cells_f = fine.cell_count(), cells_c = grid.cell_count();
  if (moments.empty() || bins == 0 || moments.size() % (bins * cells_f) != 0) return {};
  const std::size_t terms = moments.size() / (bins * cells_f);
  std::vector<double> out(bins * cells_c * terms, 0.0);
  const double weight = 1.0 / static_cast<double>(ratio[0] * ratio[1] * ratio[2]);
  for (std::size_t g = 0; g < bins; ++g)
    for (std::size_t k = 0; k < fine.cells(2); ++k)
      for (std::size_t j = 0; j < fine.cells(1); ++j)
        for (std::size_t i = 0; i < fine.cells(0); ++i) {
          const std::size_t from = (g * cells_f + fine.index(i, j, k)) * terms;
          const std::size_t to =
              (g * cells_c + grid.index(i / ratio[0], j / ratio[1], k / ratio[2])) * terms;
          for (std::size_t t = 0; t < terms; ++t) out[to + t] += weight * moments[from + t];
        }
  return out;
}

/// A coarse cell field at the fine grid's cell centres: cubic Lagrange interpolation
/// between coarse cell centres, one axis at a time (one-sided stencils at the walls).
/// Its O(H^4) error stays well below the O(h^2) differences it helps to measure; linear
/// interpolation's O(H^2) would be of their size and triple diamond's estimated error.
std::vector<double> prolong(const mesh::StructuredGrid& coarse, const std::vector<double>& field,
                            const mesh::StructuredGrid& fine) {
  std::array<std::size_t, 3> n{coarse.cells(0), coarse.cells(1), coarse.cells(2)};
  std::vector<double> current = field;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t nc = coarse.cells(axis), nf = fine.cells(axis);
    const std::size_t m = std::min<std::size_t>(4, nc);
    // The stencil and weights of each fine centre along this axis.
    std::vector<std::size_t> first(nf);
    std::vector<std::array<double, 4>> weight(nf);
    for (std::size_t i = 0; i < nf; ++i) {
      const double x = fine.lower(axis) + (static_cast<double>(i) + 0.5) * fine.spacing(axis);
      const double pos = (x - coarse.lower(axis)) / coarse.spacing(axis) - 0.5;
      const double start = std::clamp(std::floor(pos) - 1.0, 0.0, static_cast<double>(nc - m));
      first[i] = static_cast<std::size_t>(start);
      for (std::size_t a = 0; a < m; ++a) {
        double w = 1.0;
        for (std::size_t b = 0; b < m; ++b)
          if (b != a)
            w *= (pos - (start + static_cast<double>(b))) /
                 static_cast<double>(static_cast<long>(a) - static_cast<long>(b));
        weight[i][a] = w;
      }
    }
    std::array<std::size_t, 3> out_n = n;
    out_n[static_cast<std::size_t>(axis)] = nf;
    std::vector<double> next(out_n[0] * out_n[1] * out_n[2], 0.0);
    const std::array<std::size_t, 3> in_stride{1, n[0], n[0] * n[1]},
        out_stride{1, out_n[0], out_n[0] * out_n[1]};
    for (std::size_t k = 0; k < out_n[2]; ++k)
      for (std::size_t j = 0; j < out_n[1]; ++j)
        for (std::size_t i = 0; i < out_n[0]; ++i) {
          const std::array<std::size_t, 3> at{i, j, k};
          const std::size_t t = at[static_cast<std::size_t>(axis)];
          std::size_t base = 0;
          for (std::size_t d = 0; d < 3; ++d)
            if (static_cast<int>(d) != axis) base += at[d] * in_stride[d];
          double v = 0.0;
          for (std::size_t a = 0; a < m; ++a)
            v += weight[t][a] *
                 current[base + (first[t] + a) * in_stride[static_cast<std::size_t>(axis)]];
          next[i * out_stride[0] + j * out_stride[1] + k * out_stride[2]] = v;
        }
    current = std::move(next);
    n = out_n;
  }
  return current;
}

/// The order each axis's error has under the run's schemes, as the verification tests
/// measure it (docs/physics.md): space 1 (step) or 2 (diamond) in h; angle 2 in the
/// angular cell size, 1 where refraction's redistribution is on with first-order upwind
/// values (solver.angular_scheme = "upwind");
/// frequency 1 with the frequency shift's upwind fluxes, else 2 (bin-integrated fields);
/// time 1 (backward Euler) or 2 (BDF2) in dt.
double expected_order(const std::string& axis, const Simulation& sim) {
  const Scene& s = sim.scene();
  if (axis == "space") return s.scheme == SpatialScheme::diamond ? 2.0 : 1.0;
  if (axis == "time") return s.time.scheme == TimeScheme::bdf2 ? 2.0 : 1.0;
  auto on = [&](const char* name) {
    for (const Effect& e : sim.effects())
      if (e.name == name) return e.on;
    return false;
  };
  if (axis == "angle")
    return on("refraction") && s.angular_scheme == AngularScheme::upwind ? 1.0 : 2.0;
  return on("frequency_shift") ? 1.0 : 2.0;
}

/// The axes this run resolves, finest first.
std::vector<std::string> resolved_axes(const Simulation& run,
                                       std::vector<std::string>& not_estimated) {
  const Scene& s = run.scene();
  std::vector<std::string> axes{"space", "angle"};
  if (s.frequency_edges.size() > 2) {
    if (!s.redistribution.empty())
      not_estimated.push_back(
          "frequency: frequency.redistribution is a matrix over this deck's bins");
    else if (const std::string why = per_bin_emissivity(s); !why.empty())
      not_estimated.push_back("frequency: " + why);
    else
      axes.push_back("frequency");
  }
  if (s.time.transient) axes.push_back("time");
  // With a first-collision source the uncollided part (exact at probes and line points)
  // carries the ray quadrature's error, which no other axis moves. It is not estimated:
  // the quadrature is adaptive, and a coarser tolerance often repeats the same
  // subdivisions (Kobayashi 1i at 20^3: 0.01 and 0.04 give the same G at 9 of the 10
  // points of line 1A, whose error only falls at 6.25e-4), so coarser companions would
  // report no error where there is one.
  if (run.first_collision())
    not_estimated.push_back(
        "rays: the first-collision quadrature's error (adaptive: coarser tolerances often repeat "
        "its subdivisions); measure it with ordinate study --refine rays");
  return axes;
}

/// The ratio of a coarser level's spacing to a finer one's, in the length the axis's
/// order refers to: cell width, angular cell size (per direction: the square root of
/// the ordinate count's ratio unless only mu moves), bin width, time step.
double spacing_ratio(const std::string& axis, const Scene& s, const Refinement& finer,
                     const Refinement& coarser) {
  const double ratio = coarser.spacing / finer.spacing;
  const bool slab = s.dimension == 1 && s.polar_axis == quadrature::PolarAxis::x;
  return axis == "angle" && !slab ? std::sqrt(ratio) : ratio;
}

}  // namespace

SolvedScene solve_scene(const Scene& scene, int threads, const std::vector<double>* initial,
                        std::shared_ptr<FirstCollision> traced) {
  const auto t0 = std::chrono::steady_clock::now();
  SolvedScene out;
  out.sim = std::make_unique<Simulation>(scene, threads, std::move(traced));
  Simulation& sim = *out.sim;
  if (scene.time.transient) {
    TimeStepper stepper(sim);
    bool all_converged = true;
    int iterations = 0;
    out.result = stepper.run([&](const StepReport& r) {
      out.balance = r.balance;
      iterations += r.result.iterations;
      all_converged = all_converged && r.result.converged;
    });
    out.result.iterations = iterations;
    out.result.converged = out.result.converged && all_converged;
  } else {
    out.result = sim.solve(nullptr, {}, initial);
    out.balance = compute_balance(out.result, sim.materials(), sim.grid(), sim.quadrature());
  }
  out.moments = sim.moments(out.result.moments, false);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<NamedOutput> named_outputs(const Simulation& sim, const MomentFields& moments,
                                       const Balance& balance, bool every) {
  const Scene& s = sim.scene();
  std::vector<NamedOutput> out;
  for (std::size_t i = 0; i < s.probes.size(); ++i) {
    std::string name = "probe " + std::to_string(i + 1) + " (";
    for (int a = 0; a < s.dimension; ++a) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%s%g", a ? ", " : "", s.probes[i][a]);
      name += buf;
    }
    name += ") G";
    std::optional<double> ref;
    if (i < s.probe_references.size()) ref = s.probe_references[i];
    out.push_back({name, "probe " + std::to_string(i + 1),
                   sample_probe(sim.grid(), moments, s.probes[i]).incident_radiation[0], ref});
  }
  for (const AverageSpec& a : s.averages)
    out.push_back({"average '" + a.name + "' G", "average " + a.name,
                   box_average(sim.grid(), moments.incident_radiation, a.lower, a.upper, nullptr),
                   a.reference});
  // Balance terms that are negligible beside the balance's own size (a face nothing
  // reaches, no absorber) have no relative error worth a bar: left out.
  const double scale = balance.emission + balance.total_inflow() + balance.absorption +
                       balance.total_outflow() + balance.storage_scale;
  auto add = [&](const std::string& name, double v) {
    if (every || std::abs(v) > 1e-12 * scale) out.push_back({name, name, v, std::nullopt});
  };
  add("absorption", balance.absorption);
  for (int f = 0; f < 2 * s.dimension; ++f)
    add(std::string("outflow ") + kFaceNames[static_cast<std::size_t>(f)],
        balance.outflow[static_cast<std::size_t>(f)]);
  return out;
}

/// Why the companion `coarse` (level `level` below the run) cannot serve an estimate
/// along `axis`, or empty where it can.
std::string coarsening_refused(const Scene& base, const Simulation& run, const std::string& axis,
                               int level, const Refinement& at_run, const Refinement& finer,
                               const Refinement& coarse) {
  if (!(coarse.spacing > finer.spacing * 1.01))
    return "the deck's " + at_run.resolution + " cannot be coarsened further";
  if (axis == "angle" && !(base.dimension == 1 && base.polar_axis == quadrature::PolarAxis::x) &&
      std::llround(base.n_phi / std::pow(2.0, level)) < 4)
    // Two azimuths leave a multi-dimensional scene two directions per polar level: no
    // longer a quadrature whose error behaves like a power of the angular cell size.
    return "a coarser quadrature than " + finer.resolution + " would have fewer than 4 azimuths";
  if (axis == "space") {  // every resolved axis keeps at least two cells
    const mesh::StructuredGrid& g = run.grid();
    for (int a = 0; a < base.dimension; ++a)
      if (g.cells(a) >= 2 &&
          std::llround(static_cast<double>(g.cells(a)) / std::pow(2.0, level)) < 2)
        return "a coarser grid than " + finer.resolution + " would leave an axis with one cell";
  }
  return "";
}

/// Each output's error along `axis` from the companions `levels` (and `why_not`, why a
/// second one is missing), and G's per-cell error term added to `cell_sum`.
void add_axis_errors(const std::string& axis, double order, const Simulation& run,
                     const MomentFields& run_moments, const std::vector<NamedOutput>& outputs,
                     const std::vector<CompanionResult>& levels, const std::string& why_not,
                     ErrorEstimate& e, std::vector<double>& cell_sum) {
  const Scene& base = run.scene();
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    AxisSamples s;
    s.axis = axis;
    s.run = outputs[i].value;
    s.first = value_of(levels[0], outputs[i].name);
    if (levels.size() > 1) s.second = value_of(levels[1], outputs[i].name);
    s.ratio1 = levels[0].record.ratio;
    s.ratio2 = levels.size() > 1 ? levels[1].record.ratio : 2.0;
    s.expected_order = order;
    s.noise = 10.0 * base.tolerance * std::max(std::abs(s.run), std::abs(s.first));
    AxisError a = estimate_axis_error(s);
    if (levels.size() == 1 && !why_not.empty()) a.note += " (no second companion: " + why_not + ")";
    e.outputs[i].axes.push_back(a);
  }
  // G per cell: the first companion on the run's grid, at the scheme's order.
  const std::vector<double> coarse =
      axis == "space" ? prolong(*levels[0].grid, levels[0].incident_radiation, run.grid())
                      : levels[0].incident_radiation;
  const double scale = std::pow(levels[0].record.ratio, order) - 1.0;
  for (std::size_t c = 0; c < cell_sum.size(); ++c)
    cell_sum[c] += std::abs(run_moments.incident_radiation[c] - coarse[c]) / scale;
}

ErrorEstimate estimate_errors(const std::string& deck, const std::vector<std::string>& overrides,
                              const Simulation& run, const MomentFields& run_moments,
                              const Balance& run_balance, double run_seconds, int threads,
                              bool progress, const std::vector<double>* run_scatter_moments) {
  ErrorEstimate e;
  e.run_seconds = run_seconds;
  const Scene& base = run.scene();
  // The companions take the run's own choices where the run chose by itself, so that only
  // the resolution differs between them.
  std::vector<std::string> pinned = overrides;
  pinned.push_back("solver.scattering_order=" + std::to_string(base.scattering_order));
  pinned.push_back(std::string("solver.first_collision=") + (run.first_collision() ? "on" : "off"));

  const std::vector<NamedOutput> outputs = named_outputs(run, run_moments, run_balance);
  for (const NamedOutput& o : outputs)
    e.outputs.push_back({o.name, o.key, o.value, {}, o.reference});
  std::vector<double> cell_sum(run.grid().cell_count(), 0.0);

  for (const std::string& axis : resolved_axes(run, e.axes_not_estimated)) {
    const double order = expected_order(axis, run);
    const Refinement at_run = refine(base, axis, 0);
    std::vector<CompanionResult> levels;
    levels.reserve(2);  // `warm` points into the previous level's moments
    std::string why_not;
    Refinement finer = at_run;
    // Each companion starts from the next finer level's converged scattering moments:
    // as they are on the same grid (angle), or averaged onto the coarser one (space).
    // Bins and steps change the moments' layout or meaning: those start cold.
    const std::vector<double>* warm =
        axis == "angle" || axis == "space" ? run_scatter_moments : nullptr;
    const mesh::StructuredGrid* warm_grid = &run.grid();
    for (int level = 1; level <= 2; ++level) {
      Refinement coarse;
      try {
        coarse = refine(base, axis, -level);
      } catch (const io::DeckError& err) {
        why_not = err.what();
        break;
      }
      why_not = coarsening_refused(base, run, axis, level, at_run, finer, coarse);
      if (!why_not.empty()) break;
      std::vector<std::string> o = pinned;
      for (const std::string& x : coarse.overrides) o.push_back(x);
      CompanionResult r;
      try {
        Scene scene = run.scene().deck_text.empty()
                          ? io::read_deck(deck, o)
                          : io::read_deck_text(run.scene().deck_text, deck, o);
        std::vector<double> start;
        if (warm && !scene.time.transient)
          start = axis == "space" ? restrict_moments(*warm_grid, *warm, run.bins().count(), scene)
                                  : *warm;
        // Angles keep the run's grid: its traced uncollided flux serves them unchanged.
        r = solve_companion(scene, threads, start.empty() ? nullptr : &start,
                            axis == "angle" ? run.shared_first_collision() : nullptr);
      } catch (const std::exception& err) {
        why_not = coarse.resolution + ": " + err.what();
        break;
      }
      r.record.axis = axis;
      r.record.resolution = coarse.resolution;
      r.record.level = level;
      r.record.ratio = spacing_ratio(axis, base, finer, coarse);
      e.companion_seconds += r.record.seconds;
      if (progress)
        std::fprintf(stderr, "  companion %-9s %-26s %8.3f s%s\n", axis.c_str(),
                     coarse.resolution.c_str(), r.record.seconds,
                     r.record.converged ? "" : "  NOT converged");
      e.companions.push_back(r.record);
      if (!r.record.converged) {
        why_not = coarse.resolution + " did not converge";
        break;
      }
      levels.push_back(std::move(r));
      warm =
          warm && !levels.back().scatter_moments.empty() ? &levels.back().scatter_moments : nullptr;
      warm_grid = levels.back().grid.get();
      finer = coarse;
    }
    if (levels.empty()) {
      e.axes_not_estimated.push_back(axis + ": " + why_not);
      continue;
    }
    add_axis_errors(axis, order, run, run_moments, outputs, levels, why_not, e, cell_sum);
  }
  e.cell_error.resize(cell_sum.size());
  for (std::size_t c = 0; c < cell_sum.size(); ++c) e.cell_error[c] = std::abs(cell_sum[c]);
  return e;
}

void print_error_estimate(const ErrorEstimate& e) {
  std::string list;
  for (const Companion& c : e.companions)
    list += (list.empty() ? "" : "; ") + c.axis + " " + c.resolution;
  if (e.companions.empty())
    std::printf(
        "error estimate from the pilot's companions, scaled by the measured pilot-to-run "
        "difference:\n");
  else
    std::printf(
        "error estimate from %zu companions (%s): %.3g s, %.2f of the run (setup and solve)\n",
        e.companions.size(), list.c_str(), e.companion_seconds,
        e.run_seconds > 0.0 ? e.companion_seconds / e.run_seconds : 0.0);
  for (const std::string& n : e.axes_not_estimated) std::printf("  not estimated: %s\n", n.c_str());
  for (const OutputError& o : e.outputs) {
    std::printf("  %-34s %.7g +- %.2e (%.1e relative)", o.name.c_str(), o.value, o.error(),
                o.value != 0.0 ? o.error() / std::abs(o.value) : 0.0);
    for (const AxisError& a : o.axes) std::printf("  %s %+.1e", a.axis.c_str(), a.error);
    if (o.reference)
      std::printf("  | reference %.7g: error %.2e, effectivity %.2f", *o.reference, o.true_error(),
                  o.effectivity());
    std::printf("\n");
    for (const AxisError& a : o.axes)
      if (a.flagged) std::printf("      FLAGGED %s: %s\n", a.axis.c_str(), a.note.c_str());
    if (const std::string c = o.cancellation(); !c.empty())
      std::printf("      FLAGGED sum: %s\n", c.c_str());
  }
}

}  // namespace ordinate::app
