#include "solver/io/summary_writer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/core/first_collision.hpp"
#include "solver/core/probes.hpp"
#include "solver/core/reference_check.hpp"
#include "solver/io/atomic_file.hpp"
#include "solver/io/build_id.hpp"
#include "solver/io/json_writer.hpp"
#include "solver/terms/registry.hpp"

namespace ordinate::io {
namespace {

std::vector<double> components(const glm::dvec3& p, int dimension) {
  std::vector<double> v;
  for (int a = 0; a < dimension; ++a) v.push_back(p[a]);
  return v;
}

/// "error_estimate": the companions, their cost, and every output with its error bar
/// split by axis (signed: converged minus this run), flags and, where a reference
/// exists, the true error and the effectivity (estimated / true).
void write_error_estimate(JsonWriter& j, const ErrorEstimate& e) {
  j.key("error_estimate").begin_object();
  j.field("method", "companions: Richardson differences from coarser runs along each axis");
  j.field("companion_seconds", e.companion_seconds).field("run_solve_seconds", e.run_seconds);
  j.field("companion_fraction", e.run_seconds > 0.0 ? e.companion_seconds / e.run_seconds : 0.0);
  j.key("companions").begin_array();
  for (const Companion& c : e.companions)
    j.begin_object()
        .field("axis", c.axis)
        .field("level", c.level)
        .field("resolution", c.resolution)
        .field("ratio", c.ratio)
        .field("seconds", c.seconds)
        .field("iterations", c.iterations)
        .field("converged", c.converged)
        .end_object();
  j.end_array();
  j.key("axes_not_estimated").begin_array();
  for (const std::string& n : e.axes_not_estimated) j.value(n);
  j.end_array();
  j.key("outputs").begin_array();
  for (const OutputError& o : e.outputs) {
    j.begin_object().field("name", o.name).field("value", o.value).field("error", o.error());
    j.field("relative_error", o.value != 0.0 ? o.error() / std::abs(o.value) : 0.0)
        .field("flagged", o.flagged());
    if (const std::string c = o.cancellation(); !c.empty()) j.field("cancellation", c);
    if (o.reference)
      j.field("reference", *o.reference)
          .field("true_error", o.true_error())
          .field("effectivity", o.effectivity());
    j.key("by_axis").begin_array();
    for (const AxisError& a : o.axes)
      j.begin_object()
          .field("axis", a.axis)
          .field("error", a.error)
          .field("expected_order", a.expected_order)
          .field("observed_order", a.observed_order)
          .field("order_used", a.order_used)
          .field("flagged", a.flagged)
          .field("note", a.note)
          .end_object();
    j.end_array().end_object();
  }
  j.end_array().end_object();
}

}  // namespace

void write_wall_totals(JsonWriter& j, const std::vector<WallMap>& maps) {
  if (maps.empty()) return;
  j.key("walls").begin_object();
  for (const WallMap& m : maps) {
    std::vector<double> net(m.incident.size());
    for (std::size_t i = 0; i < net.size(); ++i) net[i] = m.net(i);
    j.key(kFaceNames[static_cast<std::size_t>(m.face)]).begin_object();
    j.field("incident", m.total(m.incident)).field("leaving", m.total(m.leaving));
    j.field("emitted", m.total(m.emitted)).field("net_into_wall", m.total(net));
    j.end_object();
  }
  j.end_object();
}

TimeSplit time_split(const SolveResult& result, const RunTimings& timings,
                     const TransientRecord* transient) {
  // This process's: a restarted transient's record also holds the steps before it.
  TimeSplit s;
  s.sweeps = transient ? transient->sweep_seconds - transient->restored_sweep_seconds
                       : result.sweep_seconds;
  s.dsa = transient ? transient->dsa_seconds - transient->restored_dsa_seconds : result.dsa_seconds;
  s.sweep_count = transient ? transient->sweeps - transient->restored_sweeps : result.sweeps;
  s.steps = transient ? static_cast<int>(transient->history.size()) - transient->restarted_from : 0;
  s.other = std::max(0.0, timings.solve_seconds - s.sweeps - s.dsa);
  return s;
}

double grind_time_ns(const SolveResult& result, const ProblemSize& size) {
  if (result.sweeps == 0 || size.unknowns() == 0) return 0.0;
  return 1e9 * result.sweep_seconds /
         (static_cast<double>(result.sweeps) * static_cast<double>(size.unknowns()));
}

/// Who wrote it, the deck, the problem's size, quadrature, scheme, effects and files.
static void write_problem(JsonWriter& j, const Simulation& sim,
                          const std::vector<std::string>& files) {
  const Scene& scene = sim.scene();
  const ProblemSize size = sim.size();
  const mesh::StructuredGrid& grid = sim.grid();
  j.field("ordinate_version", ORDINATE_VERSION);
  j.field("ordinate_commit", build_commit());
  j.field("deck", scene.deck_path);
  j.field("name", scene.name);
  j.field("units", scene.units == Units::si ? "si" : "natural");
  j.key("problem_size").begin_object();
  j.field("dimension", scene.dimension);
  j.key("cells_per_axis").begin_array();
  for (int a = 0; a < scene.dimension; ++a) j.value(grid.cells(a));
  j.end_array();
  j.field("cells", size.cells).field("ordinates", size.ordinates).field("bins", size.bins);
  j.field("unknowns", size.unknowns()).field("memory_bytes_estimate", size.memory_bytes);
  j.field("threads", sim.options().threads);
  j.end_object();
  j.key("quadrature").begin_object();
  j.field("n_mu", scene.n_mu).field("n_phi", scene.n_phi);
  j.field("polar_axis", scene.polar_axis == quadrature::PolarAxis::x ? "x" : "z");
  j.end_object();
  j.field("scheme", scene.scheme == SpatialScheme::step ? "step" : "diamond");
  j.key("effects").begin_array();
  for (const Effect& e : sim.effects())
    j.begin_object().field("name", e.name).field("on", e.on).field("reason", e.reason).end_object();
  j.end_array();

  j.key("files").begin_array();  // what this run wrote in its directory
  for (const std::string& f : files) j.value(f);
  j.end_array();
  j.key("beams").begin_array();  // the ordinates each beam rides
  for (const std::string& b : sim.beams()) j.value(b);
  j.end_array();
  j.key("warnings").begin_array();
  for (const std::string& w : sim.warnings()) j.value(w);
  j.end_array();
}

/// How the solve went: convergence, the method that ran, the terms, the change history.
static void write_iteration(JsonWriter& j, const Scene& scene, const SolveResult& result) {
  j.key("iteration").begin_object();
  j.field("converged", result.converged);
  j.field("diagnosis", result.diagnosis);
  j.field("interrupted", result.interrupted);
  j.field("input_invalid", result.input_invalid);  // a field went bad mid-run: partial, exit 1
  j.field("iterations", result.iterations).field("sweeps", result.sweeps);
  j.field("tolerance", scene.tolerance);
  j.field("final_change", result.change_history.empty() ? 0.0 : result.change_history.back());
  j.field("spectral_radius", result.spectral_radius);
  j.field("scattering_kernel", result.scattering_kernel);
  j.field("method", result.method);
  j.key("terms").begin_array();  // the operator terms the solve was built from
  for (const std::string& t : result.terms) j.value(t);
  j.end_array();
  j.field("diffusion_iterations", result.diffusion_iterations);
  j.field("negative_fixups_output_sweep", result.negative_fixups);
  j.field("change_history", result.change_history);
  j.end_object();
}

/// Where the time went (and, with a traced first-collision source, what tracing cost).
static void write_timing(JsonWriter& j, const Simulation& sim, const SolveResult& result,
                         const RunTimings& timings, const TransientRecord* transient) {
  const ProblemSize size = sim.size();
  j.key("timing").begin_object();
  // Over the whole run: a transient's sweeps and DSA summed over its steps.
  const TimeSplit split = time_split(result, timings, transient);
  j.field("setup_seconds", timings.setup_seconds).field("solve_seconds", timings.solve_seconds);
  j.field("output_seconds", timings.output_seconds).field("sweep_seconds", split.sweeps);
  j.field("dsa_seconds", split.dsa).field("other_solve_seconds", split.other);
  SolveResult all;
  all.sweeps = split.sweep_count;
  all.sweep_seconds = split.sweeps;
  j.field("sweeps", all.sweeps).field("grind_time_ns", grind_time_ns(all, size));
  if (split.steps > 0)
    j.field("solve_seconds_per_step", timings.solve_seconds / static_cast<double>(split.steps));
  j.end_object();
  if (result.first_collision) {  // what tracing the uncollided flux cost (solve_seconds includes
                                 // it)
    const SolveResult::FirstCollisionCost& fc = *result.first_collision;
    j.key("first_collision").begin_object();
    j.field("ray_tracing_seconds", fc.seconds).field("rays", fc.rays).field("targets", fc.targets);
    j.field("rays_per_target",
            fc.targets ? static_cast<double>(fc.rays) / static_cast<double>(fc.targets) : 0.0);
    j.field("source_boxes", fc.source_boxes);
    j.field("collided_imbalance", fc.collided_imbalance)
        .field("uncollided_imbalance", fc.uncollided_imbalance);
    j.field("cell_tolerance", fc.cell_tolerance).field("point_tolerance", fc.point_tolerance);
    if (fc.beam_samples > 0) {  // beams along curved rays, deposited per cell
      j.field("beam_rays_per_face_cell_axis", fc.beam_samples);
      if (std::isfinite(fc.beam_quadrature_error))
        j.field("beam_quadrature_error", fc.beam_quadrature_error);
      else
        j.field("beam_quadrature_error",
                "not estimated: the finer deposition would exceed the "
                "ray limit");
    }
    j.end_object();
  }
}

/// A transient's steps: scheme, times and each step's record.
static void write_transient(JsonWriter& j, const TransientRecord* transient) {
  j.key("time").begin_object();
  j.field("scheme", transient->scheme)
      .field("step", transient->step)
      .field("steps", transient->steps);
  j.field("start", transient->start)
      .field("end", transient->end)
      .field("output_times", transient->output_times);
  j.field("restarted_from_step", transient->restarted_from);
  j.key("history").begin_array();
  for (const auto& h : transient->history)
    j.begin_object()
        .field("time", h.time)
        .field("iterations", h.iterations)
        .field("converged", h.converged)
        .field("relative_imbalance", h.relative_imbalance)
        .field("storage", h.storage)
        .end_object();
  j.end_array().end_object();
}

/// The balance's gains and losses by name, face by face.
static void write_balance(JsonWriter& j, const Scene& scene, const Balance& balance) {
  j.key("balance").begin_object();
  j.field("emission", balance.emission)
      .field("absorption", balance.absorption)
      .field("storage", balance.storage);
  j.field("frequency_shift_gain", balance.frequency_gain)
      .field("frequency_shift_loss", balance.frequency_loss);
  j.field("frequency_leakage", balance.frequency_leakage);
  j.key("inflow").begin_object();
  for (int f = 0; f < 2 * scene.dimension; ++f) j.field(kFaceNames[f], balance.inflow[f]);
  j.end_object();
  j.key("outflow").begin_object();
  for (int f = 0; f < 2 * scene.dimension; ++f) j.field(kFaceNames[f], balance.outflow[f]);
  j.end_object();
  j.key("registered_terms").begin_object();  // what each registered term removes
  const auto& registrations = registered_terms();
  for (std::size_t i = 0; i < registrations.size(); ++i)
    for (const DeckTermTable& t : scene.deck_terms)
      if (t.section == registrations[i].section) j.field(t.section, balance.registered_loss[i]);
  j.end_object();
  j.field("relative_imbalance", balance.relative_imbalance());
  j.end_object();
}

/// The deck's references against this run, probes, per-bin centroids and box averages.
static void write_samples(JsonWriter& j, const Simulation& sim, const MomentFields& moments) {
  const Scene& scene = sim.scene();
  const mesh::StructuredGrid& grid = sim.grid();
  j.field("reference_tolerance", scene.reference_tolerance);
  {  // the deck's reference values against this run: what the run's last line reports
    const ReferenceComparison ref = compare_with_references(scene, grid, moments);
    j.key("reference_comparison").begin_object();
    j.field("compared", ref.compared).field("within_tolerance", ref.within);
    j.field("worst_relative_error", ref.worst).field("worst_at", ref.worst_at);
    j.end_object();
  }
  j.field("probe_interpolation",
          moments.gather ? "final gather: curved rays from the point over the sphere through the "
                           "solved source (output.probe_method)"
          : moments.exact
              ? "uncollided part at the point itself; the collided part multilinear between cell "
                "centres"
              : "multilinear between cell centres; constant within half a cell of the boundary");
  j.key("probes").begin_array();
  for (const glm::dvec3& p : scene.probes) {
    j.begin_object();
    j.field("point", components(p, scene.dimension));
    const MomentFields at = sample_probe(grid, moments, p);
    j.field("incident_radiation", at.incident_radiation[0]);
    j.field("energy_density", at.energy_density[0]);
    j.field("photon_density", at.photon_density[0]);
    j.field("vector_irradiance", at.irradiance).field("pressure_tensor", at.pressure);
    const std::size_t index = static_cast<std::size_t>(&p - scene.probes.data());
    if (index < scene.probe_references.size()) j.field("reference", scene.probe_references[index]);
    j.end_object();
  }
  j.end_array();
  if (!moments.bin_incident_radiation
           .empty()) {  // per-bin centroid of G: where each bin's light is
    j.key("bin_centroids").begin_array();
    const std::size_t nc = moments.cells;
    for (std::size_t g = 0; g < sim.bins().count(); ++g) {
      double sum = 0.0;
      glm::dvec3 first(0.0);
      for (std::size_t k = 0; k < grid.cells(2); ++k)
        for (std::size_t jj = 0; jj < grid.cells(1); ++jj)
          for (std::size_t i = 0; i < grid.cells(0); ++i) {
            const double v = moments.bin_incident_radiation[g * nc + grid.index(i, jj, k)];
            sum += v;
            first += v * grid.cell_center(i, jj, k);
          }
      j.value(components(sum > 0.0 ? first / sum : first, scene.dimension));
    }
    j.end_array();
  }
  j.key("averages").begin_array();
  for (const AverageSpec& a : scene.averages) {
    std::size_t used = 0;
    const double g = box_average(grid, moments.incident_radiation, a.lower, a.upper, &used);
    j.begin_object().field("name", a.name).field("lower", components(a.lower, scene.dimension));
    j.field("upper", components(a.upper, scene.dimension))
        .field("incident_radiation", g)
        .field("cells", used);
    if (a.reference) j.field("reference", *a.reference);
    j.end_object();
  }
  j.end_array();
}

void write_summary(const std::filesystem::path& file, const Simulation& sim,
                   const SolveResult& result, const MomentFields& moments, const Balance& balance,
                   const RunTimings& timings, const TransientRecord* transient,
                   const std::vector<std::string>& files, const ErrorEstimate* estimate,
                   const std::function<void(JsonWriter&)>& extra_record) {
  const Scene& scene = sim.scene();
  std::ostringstream out;
  {
    JsonWriter j(out);
    j.begin_object();
    write_problem(j, sim, files);
    write_iteration(j, scene, result);
    write_timing(j, sim, result, timings, transient);
    if (transient) write_transient(j, transient);
    write_balance(j, scene, balance);
    write_samples(j, sim, moments);
    if (estimate) write_error_estimate(j, *estimate);
    if (extra_record) extra_record(j);
    j.end_object();
    out << '\n';
  }
  write_file_atomically(file, out.str());
}

}  // namespace ordinate::io
