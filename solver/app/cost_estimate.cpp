#include "solver/app/cost_estimate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "solver/core/simulation.hpp"
#include "solver/core/time_stepper.hpp"

namespace ordinate::app {

namespace {

constexpr double kPilotCells = 4096;     // at most (4096 in 1D, 64^2 in 2D, 16^3 in 3D)
constexpr double kPilotUnknowns = 4e6;   // and at most this many unknowns

/// The scene on a coarser grid of the same domain; a transient keeps its step and runs one.
Scene pilot_of(const Scene& scene, double step_length) {
  Scene pilot = scene;
  const double per_cell = static_cast<double>(scene.n_mu) * scene.n_phi * static_cast<double>(scene.frequency_edges.size() - 1);
  auto n = static_cast<std::size_t>(std::round(std::pow(kPilotCells, 1.0 / scene.dimension)));
  while (n > 2 && per_cell * std::pow(static_cast<double>(n), scene.dimension) > kPilotUnknowns) n /= 2;
  for (int a = 0; a < scene.dimension; ++a) pilot.cells[static_cast<std::size_t>(a)] = std::min(scene.cells[static_cast<std::size_t>(a)], n);
  pilot.write_vtk = false;
  if (scene.time.transient) {
    pilot.time.step = step_length;
    pilot.time.cfl = 0.0;
    pilot.time.end = scene.time.start + step_length;
  }
  return pilot;
}

struct PilotRun {
  double grind_ns, sweeps;
  std::string method;
  bool converged;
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
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double unknowns = static_cast<double>(sim.size().unknowns());
  const double grind = result.sweeps > 0 ? seconds * 1e9 / (unknowns * result.sweeps) : 0.0;
  return {grind, static_cast<double>(result.sweeps), result.method, result.converged};
}

}  // namespace

CostEstimate estimate_cost(const Scene& scene, int threads, std::size_t unknowns, int steps, double step_length) {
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
  const bool anisotropic = std::any_of(scene.regions.begin(), scene.regions.end(), [](const RegionSpec& r) {
    return r.henyey_greenstein_g && *r.henyey_greenstein_g != 0.0 && r.sigma_s;
  });
  if (anisotropic && scene.scattering_order > 0) {
    e.orders.push_back({scene.scattering_order, run.grind_ns});
    for (int order : {scene.scattering_order / 2, 0}) {
      if (order >= scene.scattering_order || (order > 0 && order == e.orders.back().order)) continue;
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
