#include "solver/app/cost_estimate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "solver/core/simulation.hpp"
#include "solver/core/time_stepper.hpp"

namespace ordinate::app {

namespace {

constexpr double kPilotCells = 4096;    // at most (4096 in 1D, 64^2 in 2D, 16^3 in 3D)
constexpr double kPilotUnknowns = 4e6;  // and at most this many unknowns

/// The scene on a coarser grid of the same domain; a transient keeps its step and runs one.
Scene pilot_of(const Scene& scene, double step_length) {
  Scene pilot = scene;
  const double per_cell = static_cast<double>(scene.n_mu) * scene.n_phi *
                          static_cast<double>(scene.frequency_edges.size() - 1);
  auto n = static_cast<std::size_t>(std::round(std::pow(kPilotCells, 1.0 / scene.dimension)));
  while (n > 2 && per_cell * std::pow(static_cast<double>(n), scene.dimension) > kPilotUnknowns)
    n /= 2;
  for (int a = 0; a < scene.dimension; ++a)
    pilot.cells[static_cast<std::size_t>(a)] =
        std::min(scene.cells[static_cast<std::size_t>(a)], n);
  pilot.write_vtk = false;
  if (scene.time.transient) {  // one step: the deck's length, or its cfl on the pilot's cells
    double h = INFINITY;
    for (int a = 0; a < scene.dimension; ++a) {
      const auto i = static_cast<std::size_t>(a);
      h = std::min(h, (scene.upper[i] - scene.lower[i]) / static_cast<double>(pilot.cells[i]));
    }
    const double dt =
        step_length > 0.0 ? step_length : scene.time.cfl * h / PhysicalConstants::of(scene.units).c;
    pilot.time.step = dt;
    pilot.time.cfl = 0.0;
    pilot.time.end = scene.time.start + dt;
  }
  return pilot;
}

struct PilotRun {
  double grind_ns, sweeps;
  std::string method;
  bool converged;
  std::vector<double> incident_radiation;  // G per pilot cell
};

PilotRun run_pilot(const Scene& pilot, int threads) {
  Simulation sim(pilot, threads);
  const auto start = std::chrono::steady_clock::now();
  SolveResult result;
  if (pilot.time.transient) {
    TimeStepper stepper(sim);
    result = stepper.run([](const StepReport&) {});
  } else {
    result = sim.solve();
  }
  // The whole solve's time per unknown per sweep: sweeps plus what the iteration adds
  // (sources, diffusion solves, Krylov vectors), which is what the run will pay.
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double unknowns = static_cast<double>(sim.size().unknowns());
  const double grind = result.sweeps > 0 ? seconds * 1e9 / (unknowns * result.sweeps) : 0.0;
  return {grind, static_cast<double>(result.sweeps), result.method, result.converged,
          sim.moments(result.moments).incident_radiation};
}

}  // namespace

std::optional<OrderChoice> choose_scattering_order(const Scene& scene, int threads,
                                                   double step_length) {
  const bool anisotropic =
      std::any_of(scene.regions.begin(), scene.regions.end(), [](const RegionSpec& r) {
        return r.henyey_greenstein_g && *r.henyey_greenstein_g != 0.0 && r.sigma_s;
      });
  if (!anisotropic || scene.scattering_order_given || !scene.redistribution.empty())
    return std::nullopt;
  // Degrees l < n_mu are all the quadrature resolves: a higher order adds nothing.
  const int highest = std::min(16, std::max(1, scene.n_mu - 1));
  Scene pilot = pilot_of(scene, step_length);
  auto g_at = [&](int order) {
    pilot.scattering_order = order;
    return run_pilot(pilot, threads).incident_radiation;
  };
  const std::vector<double> best = g_at(highest);
  const double scale = *std::max_element(best.begin(), best.end());
  const double allowed = 0.25 * scene.reference_tolerance;
  for (int order : {1, 2, 4, 8}) {
    if (order >= highest) break;
    const std::vector<double> g = g_at(order);
    double change = 0.0;
    for (std::size_t c = 0; c < g.size(); ++c) change = std::max(change, std::abs(g[c] - best[c]));
    change /= scale > 0.0 ? scale : 1.0;
    if (change <= allowed) {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "P%d chosen by accuracy: on a %zu-cell pilot it changes G by %.2g of its "
                    "largest value from P%d "
                    "(within a quarter of output.reference_tolerance = %g)",
                    order, best.size(), change, highest, scene.reference_tolerance);
      return OrderChoice{order, buf};
    }
  }
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "P%d chosen by accuracy: no lower order stays within a quarter of "
                "output.reference_tolerance = %g on a pilot",
                highest, scene.reference_tolerance);
  return OrderChoice{highest, buf};
}

void apply_order_choice(Scene& scene, int threads) {
  if (const auto choice = choose_scattering_order(scene, threads, scene.time.step)) {
    scene.scattering_order = choice->order;
    scene.scattering_order_note = choice->reason;
  }
}

CostEstimate estimate_cost(const Scene& scene, int threads, std::size_t unknowns, int steps,
                           double step_length) {
  CostEstimate e;
  const Scene pilot = pilot_of(scene, step_length);
  e.pilot_cells = pilot.cells[0] * pilot.cells[1] * pilot.cells[2];
  const PilotRun run = run_pilot(pilot, threads);
  e.grind_ns = run.grind_ns;
  e.sweeps = run.sweeps;
  e.method = run.method;
  e.pilot_converged = run.converged;
  e.solves = scene.time.transient ? steps : 1;
  e.seconds = e.grind_ns * 1e-9 * static_cast<double>(unknowns) * e.sweeps * e.solves;
  const bool anisotropic =
      std::any_of(scene.regions.begin(), scene.regions.end(), [](const RegionSpec& r) {
        return r.henyey_greenstein_g && *r.henyey_greenstein_g != 0.0 && r.sigma_s;
      });
  if (anisotropic && scene.scattering_order > 0) {
    // Timed again for the comparison: the first run also paid the process's first touch
    // of its memory and the thread team's start, which the lower orders' runs find ready
    // (P16 read 12x P8 on slab_hg.toml; warm, about 2x).
    e.orders.push_back({scene.scattering_order, run_pilot(pilot, threads).grind_ns});
    for (int order : {scene.scattering_order / 2, 0}) {
      if (order >= scene.scattering_order || (order > 0 && order == e.orders.back().order))
        continue;
      Scene lower = pilot;
      lower.scattering_order = std::max(order, 1);
      if (order == 0)
        for (RegionSpec& r : lower.regions) r.henyey_greenstein_g.reset();
      e.orders.push_back({order, run_pilot(lower, threads).grind_ns});
    }
  }
  return e;
}

}  // namespace ordinate::app
